// compasscal: a netCDF file's header checked against the file's size before
// netCDF-C parses it (docs/design.md §13).  netCDF-C's classic-format parser
// allocates what a header's counts and lengths say before it finds the
// bytes missing (4-16 GB seen from a 200-byte file) and reads variables at
// whatever offsets the header gives.  So before a file reaches nc_open or
// nc_open_mem we read the classic header (CDF-1 'CDF\x01', CDF-2 'CDF\x02',
// CDF-5 'CDF\x05'; the format is Unidata's "NetCDF Classic Format
// Specification") ourselves and require that every count, name, attribute
// value, and every variable's data (its dimensions' lengths times its type's
// size, from its begin offset) fit in the file.  For an HDF5-based netCDF-4
// file we check that the file is as long as its superblock says (not
// truncated); the rest of an HDF5 file's structure is left to libhdf5.
// Anything else is not a netCDF file.  Errors are std::runtime_error
// "NAME: netCDF header: what is wrong" naming the field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace compasscal {

/// Check size bytes at data, called name in messages.  Throws
/// std::runtime_error when they are not a netCDF file whose header fits.
void checkNetcdfHeader(const std::string& name, const std::uint8_t* data, std::size_t size);

/// The end of an HDF5 (netCDF-4) file image as its superblock records it
/// (base address + end-of-file address, bytes); size when the image is not
/// HDF5, its superblock is of a version after 3, or the address is
/// undefined or beyond size.  An image built in memory is longer than this
/// (HDF5's core driver allocates in 64 kB steps).
std::size_t hdf5EndOfFile(const std::uint8_t* data, std::size_t size);

/// Check the file at path, reading only as much of it as its header needs.
/// Throws std::runtime_error naming path when it cannot be read, is not a
/// netCDF file, or its header does not fit in it.
void checkNetcdfFileHeader(const std::string& path);

}  // namespace compasscal
