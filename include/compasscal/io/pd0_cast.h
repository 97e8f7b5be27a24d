// compasscal: turn a decoded PD0 file into the LadcpCast the pipeline uses.
#pragma once

#include "compasscal/core/ladcp_cast.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/rdi_transform.h"

namespace compasscal {

/// Options of pd0ToLadcpCast.
struct Pd0CastOptions {
  Pd0TransformOptions transform;  ///< 3-beam solutions etc.
  /// Subtract the heading bias EB from the recorded heading (and rotate the
  /// velocities with the result), so that heading and velocities refer to
  /// magnetic north as LadcpCast requires: RDI firmware adds EB (normally the
  /// declination) to the compass before recording EH and before its own
  /// earth transform, so data recorded in earth coordinates are rotated back
  /// by EB (w * exp(+i EB)).  A note goes to `warnings` whenever EB != 0.
  bool remove_heading_bias = true;
  /// Latitude, deg (-90..90), for pressure -> depth (UNESCO 1983, pressure_depth.h); NaN
  /// means 45 deg.
  double latitude_deg = 45.0;
};

/// Convert a decoded PD0 file into a LadcpCast: time (UTC s), heading /
/// pitch / roll (deg, as recorded; heading minus EB per the options),
/// bin_distance = bin-1 distance + c * cell size (m; RDI's cell geometry is
/// already vertical), looks_down from the system configuration word (majority
/// over the ensembles), u v w = water velocity relative to the package in
/// earth coordinates, magnetic north, m/s (NaN = bad, and for ensembles with
/// impossible attitude).  depth (m) from the pressure sensor when the fixed
/// leader lists one as available (sensors_available bit 5), else NaN.
/// `warnings` (optional) receives notes on what was assumed.  Throws
/// Pd0Error (the file, the byte offset of the ensemble) naming both
/// ensembles where an ensemble's time is not after the one before it (NaN
/// times are skipped).
LadcpCast pd0ToLadcpCast(const Pd0File& file, const Pd0CastOptions& opt = {},
                         std::vector<std::string>* warnings = nullptr);

}  // namespace compasscal
