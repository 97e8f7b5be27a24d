// compasscal: the structure of a MATLAB Level 5 MAT file checked before
// matio reads it (docs/design.md §13).  matio trusts what a file's bytes
// say: the 20-byte header of a file it takes for MAT v4, or the dimensions
// of a v5 array, size its allocations (7.5 GB from a 47 kB file whose one
// dimension was changed, under the fuzzer), and a variable cut short or a
// corrupt zlib stream is read without an error, the missing data left
// uninitialised.  This header knows the format only (after MathWorks'
// "MAT-File Format", Level 5), not what a SADCP file holds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace compasscal {

/// Largest number of values in one array (2^28, as the netCDF readers'
/// bound from disk), and largest inflated size of one compressed element
/// (2^31 bytes).
constexpr std::size_t kMat5MaxValues = std::size_t{1} << 28;
constexpr std::size_t kMat5MaxInflatedBytes = std::size_t{1} << 31;

/// Refuse, with std::runtime_error "PATH: ..." naming the element (its
/// index and byte offset, the variable and field names on the way down),
/// a MAT file that is not a well-formed Level 5 file:
/// - no 128-byte header ending in the endian indicator "IM" or "MI"
///   ("cannot open as a MATLAB file", MAT v4 is not read), or a version
///   other than 0x0100 (Level 5) and 0x0200 (v7.3: HDF5 inside, returned
///   from at once and left to matio);
/// - an element whose tag or data run past the file or its enclosing
///   element ("truncated MAT file");
/// - a compressed element that does not inflate to the end of its zlib
///   stream with the right Adler-32 checksum, or inflates to more than
///   kMat5MaxInflatedBytes ("corrupt MAT file");
/// - an array (miMATRIX, inflated ones too, recursively through struct
///   fields and cells, at most 32 deep) whose sub-elements are not those of
///   its class, whose dimensions are negative, fewer than two, or give more
///   than kMat5MaxValues values, or whose data hold other than its values
///   times the size of their stored type ("malformed MAT file").
/// These are necessary conditions of a file MATLAB, Octave, scipy or matio
/// writes, so no valid file is refused; classes other than numeric,
/// logical, char, struct, object, cell and sparse (function handles,
/// opaque objects such as MATLAB strings) are refused as not read here.
/// The file is read one top-level element at a time (so at most the
/// largest element is in memory, as matio will have it); a missing or
/// unreadable file returns without a word, for matio to report.
void checkMat5File(const std::string& path);

}  // namespace compasscal
