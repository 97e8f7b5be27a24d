// compasscal: PD0 -> LadcpCast (see pd0_cast.h).
#include "compasscal/io/pd0_cast.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "compasscal/core/conventions.h"
#include "compasscal/core/pressure_depth.h"

namespace compasscal {

namespace {

/// Refuse a file whose ensembles go back in time (an instrument clock reset,
/// or files concatenated out of order): naming the file, both ensembles
/// (number and byte offset) and their times.  Ensembles without a time
/// (an invalid RTC date, NaN) are left to the cast's own screening.
void requireTimeOrder(const Pd0File& file) {
  const Pd0Ensemble* last = nullptr;
  for (const Pd0Ensemble& e : file.ensembles) {
    if (!std::isfinite(e.time)) continue;
    if (last && !(e.time > last->time)) {
      std::ostringstream s;
      s << "ensemble " << e.number << " at " << isoTime(e.time) << " is not after ensemble "
        << last->number << " (byte offset " << last->byte_offset << ") at "
        << isoTime(last->time)
        << ": the ensembles must be in time order (a clock reset, or files joined out of order?)";
      throw Pd0Error(file.source, e.byte_offset, s.str());
    }
    last = &e;
  }
}

}  // namespace

LadcpCast pd0ToLadcpCast(const Pd0File& file, const Pd0CastOptions& opt,
                         std::vector<std::string>* warnings) {
  requireTimeOrder(file);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Pd0Config& cfg = file.config;
  LadcpCast cast;
  cast.source = file.source;
  cast.recorded_coordinates = coordinatesName(cfg.coordinates);
  cast.looks_down = !cfg.looks_up;
  cast.head = cast.looks_down ? "down" : "up";
  const std::size_t nj = file.ensembles.size();
  const std::size_t nc = static_cast<std::size_t>(cfg.cells);
  for (std::size_t c = 0; c < nc; ++c) cast.bin_distance.push_back(cfg.cellDistance(static_cast<int>(c)));

  const bool earth_recorded = cfg.coordinates == Pd0Coordinates::Earth;
  const double bias = opt.remove_heading_bias ? cfg.heading_bias_deg : 0.0;
  if (warnings && cfg.heading_bias_deg != 0.0) {
    std::ostringstream s;
    s << file.source << ": heading bias EB = " << cfg.heading_bias_deg << " deg in the fixed leader; ";
    if (bias != 0.0) {
      s << "subtracted from the recorded heading"
        << (earth_recorded ? " and the recorded earth velocities rotated back by it" : "")
        << " to refer the cast to magnetic north";
    } else {
      s << "left in the heading (remove_heading_bias off)";
    }
    warnings->push_back(s.str());
  }
  if (warnings && cfg.heading_alignment_deg != 0.0) {
    std::ostringstream s;
    s << file.source << ": heading alignment EA = " << cfg.heading_alignment_deg
      << " deg; taken as applied by the instrument to the recorded heading";
    warnings->push_back(s.str());
  }
  const bool have_pressure = (cfg.sensors_available & 0x20) != 0;
  const double lat = std::isfinite(opt.latitude_deg) ? opt.latitude_deg : 45.0;

  // Earth velocities with the heading the cast reports.
  Pd0File shifted;
  const Pd0File* src = &file;
  if (bias != 0.0 && !earth_recorded) {
    shifted = file;
    for (Pd0Ensemble& e : shifted.ensembles) e.heading_deg = wrap360(e.heading_deg - bias);
    src = &shifted;
  }
  const Pd0Velocities earth = toEarthVelocities(*src, opt.transform);

  cast.time.resize(nj);
  cast.depth.resize(nj);
  cast.heading.resize(nj);
  cast.pitch.resize(nj);
  cast.roll.resize(nj);
  cast.u.assign(nj * nc, nan);
  cast.v.assign(nj * nc, nan);
  cast.w.assign(nj * nc, nan);
  for (std::size_t j = 0; j < nj; ++j) {
    const Pd0Ensemble& e = src->ensembles[j];
    cast.time[j] = e.time;
    cast.heading[j] = earth_recorded ? wrap360(e.heading_deg - bias) : e.heading_deg;
    cast.pitch[j] = e.pitch_deg;
    cast.roll[j] = e.roll_deg;
    cast.depth[j] = (have_pressure && std::isfinite(e.pressure_dbar))
                        ? depthFromPressureUnesco1983(e.pressure_dbar, lat)
                        : nan;
    if (!e.attitude_ok) continue;
    for (std::size_t c = 0; c < nc; ++c) {
      Complex wh(earth.at(j, c, 0), earth.at(j, c, 1));
      // Earth data rotated by the instrument with EB: back to magnetic north.
      if (earth_recorded && bias != 0.0) wh = magneticToTrue(wh, -bias);
      cast.u[j * nc + c] = wh.real();
      cast.v[j * nc + c] = wh.imag();
      cast.w[j * nc + c] = earth.at(j, c, 2);
    }
  }
  return cast;
}

}  // namespace compasscal
