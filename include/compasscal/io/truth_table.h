// compasscal: the simulator's truth per station (truth.csv).
#pragma once

#include <string>
#include <vector>

#include "compasscal/core/heading_model.h"

namespace compasscal {

/// What the simulator knows of one station.  Angles in degrees, fields nT.
struct TruthRow {
  int station = 0;
  double time = 0;            ///< cast start, UTC s since 1970
  double lat = 0, lon = 0;    ///< station position, deg
  std::string segment;        ///< compass name
  double H_nT = 0;            ///< Earth's horizontal field
  bool from_field = true;     ///< error from a spurious field (else (a, b) walk)
  double bf_nT = 0, br_nT = 0;///< spurious field (from_field only)
  double a_deg = 0, b_deg = 0;///< first harmonic of the true C(theta_M)
  double amp_deg = 0;         ///< hypot(a, b)
  /// The full deviation card (from_field with soft iron or a mounting
  /// offset; columns mounting_deg, S_ff, S_fs, S_sf, S_ss, c0_deg, a2_deg,
  /// b2_deg, appended when some row has one): soft iron S row-major in
  /// forward/starboard axes, the mounting offset (deg), and the mean and
  /// second harmonic of the true C(theta_M) (deg).  A sinusoid compass
  /// (from_field false) may have a mounting offset alone: then C = c0 + a
  /// cos + b sin with c0_deg = mounting_deg, has_card false, and its row
  /// leaves the soft-iron columns empty.
  bool has_card = false;
  double soft_iron[4] = {0, 0, 0, 0};
  double mounting_deg = 0;
  double c0_deg = 0, a2_deg = 0, b2_deg = 0;
  std::string package;        ///< "spin" or "kite"
  double declination_deg = 0; ///< declination the simulator used
  double drift_ms = 0;        ///< on-station ship drift speed
  /// The package's offset from the ship mid-cast (east, north, m: the
  /// simulator's package_lag_m draw, against the drift; the offset is
  /// sin(pi t / cast_s) times it plus the swing) and the cast's length (s).
  /// In memory only (not in truth.csv).
  double package_offset_east_m = 0, package_offset_north_m = 0, cast_s = 0;
  /// Up-looking head's compass (columns up_bf_nT, up_br_nT, up_a_deg,
  /// up_b_deg, appended only when some row has an up head): spurious field
  /// (nT, 0 = perfect compass) and first harmonic of its C(theta_M) (deg).
  bool has_up = false;
  double up_bf_nT = 0, up_br_nT = 0, up_a_deg = 0, up_b_deg = 0;

  /// The exact true correction: the deviation card (has_card), else hard
  /// iron from (bf, br, H), else the sinusoid.
  HeadingModel model() const;
  /// The up head's exact true correction (hard iron from up_bf, up_br, H).
  HeadingModel upModel() const;
};

/// Write truth.csv (temporary file + rename).  Throws std::runtime_error.
void writeTruthCsv(const std::vector<TruthRow>& rows, const std::string& path);
/// Read truth.csv; errors name the file and line.
std::vector<TruthRow> readTruthCsv(const std::string& path);

}  // namespace compasscal
