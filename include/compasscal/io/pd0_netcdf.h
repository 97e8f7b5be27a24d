// compasscal: write a decoded PD0 file to netCDF-4, in dolfyn's layout.
#pragma once

#include <string>

#include "compasscal/io/pd0_reader.h"

namespace compasscal {

/// Write `file` to the netCDF-4 file `path` (written to "<path>.partial" and
/// renamed on success, so `path` is never left half-written).  Variables use
/// the names and dimension order of the dolfyn RDI reader where dolfyn has
/// them: dimensions time, range, beam, dir; time(time) s since 1970 UTC,
/// range(range) m, number(time), heading / pitch / roll (time) deg, temp
/// degC, salinity psu, c_sound m/s, depth m, pressure dbar,
/// vel(dir, range, time) m/s in the recorded frame (attribute ref_frame),
/// amp / corr / prcnt_gd (beam, range, time) counts / %, and with bottom
/// track dist_bt(beam, time) m, vel_bt(dir, time) m/s.  Added here:
/// vel_earth(dir, range, time) and vel_bt_earth(dir, time) (east, north, up,
/// error, m/s, north of the recorded heading; omitted when the recorded frame
/// cannot be rotated to earth), attitude_ok(time), and the decode report as
/// global attributes.  Throws std::runtime_error naming `path` on failure.
void writePd0Netcdf(const Pd0File& file, const std::string& path);

}  // namespace compasscal
