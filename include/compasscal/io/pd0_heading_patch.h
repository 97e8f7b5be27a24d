// compasscal: rewrite the heading of a PD0 file's ensembles in place (the
// bytes of the file), the way a corrected compass would have recorded them
// (docs/design.md §9).
//
// Per ensemble: the variable leader's heading EH (bytes 18..19, 0.01 deg)
// becomes the new heading; in files recorded in earth coordinates (EX bits
// 4..3 = 11) the water velocities (velocity block 0x0100, beams 1 and 2 =
// east, north of every cell) and the bottom-track velocities (block 0x0600,
// bytes 24..27) are turned by the change of heading C = new - old,
// (E + iN)' = (E + iN) exp(-iC) (clockwise by C), rounded to whole mm/s;
// vertical and error velocities are unchanged, a component pair with a bad
// value (-32768) is left as recorded.  Then the checksum is rewritten.
// Every other byte is unchanged; in beam, instrument and ship coordinates
// only the heading and the checksum change (the heading enters later, when
// the velocities are turned to earth coordinates).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "compasscal/io/pd0_reader.h"

namespace compasscal {

struct Pd0HeadingPatchReport {
  std::size_t ensembles_patched = 0;   ///< heading rewritten
  std::size_t ensembles_left = 0;      ///< new heading NaN: left as recorded
  std::size_t velocity_pairs_turned = 0;  ///< earth (E, N) cell pairs rotated
  std::size_t bottom_track_turned = 0;    ///< ensembles with BT (E, N) rotated
};

/// Patch `bytes` (a whole PD0 file) whose decode is `decoded`
/// (decodePd0 of the same bytes): ensemble k of decoded.ensembles gets the
/// recorded heading new_heading_deg[k] (deg, any real, stored wrapped to
/// [0, 360) at 0.01 deg; NaN leaves the ensemble untouched).  Bytes the
/// decoder skipped stay as they are.  Throws std::invalid_argument when the
/// sizes disagree or an ensemble's layout is not where the decode says.
Pd0HeadingPatchReport patchPd0Headings(std::vector<std::uint8_t>* bytes, const Pd0File& decoded,
                                       const std::vector<double>& new_heading_deg);

}  // namespace compasscal
