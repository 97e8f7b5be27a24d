#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <netcdf>
#include <stdexcept>
#include <tuple>

#include "compasscal/core/conventions.h"
#include "compasscal/core/geodesy.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_input.h"
#include "compasscal/io/velocity_units.h"

namespace compasscal {

using namespace netCDF;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Bounds of plausible SADCP data (docs/design.md §13).
constexpr double kMaxMedianSpeedMs = 2.5;   ///< faster than any ocean current
constexpr double kMinMedianSpeedMs = 0.005; ///< slower than any: m/s read as cm/s
constexpr double kMaxVelocityMs = 20;       ///< beyond any ADCP's ambiguity velocity
constexpr double kMaxDepthM = 12000;

/// Seconds since 1970 of the origin in "days since YYYY-MM-DD[ hh:mm:ss]".
double timeOrigin(const NetcdfInput& f) {
  const std::string units = f.textAttribute("time", "units");
  const std::string key = "days since ";
  if (units.compare(0, key.size(), key) != 0)
    f.fail("variable 'time': units " + quotedText(units, 60) + " are not 'days since ...'");
  try {
    return parseIsoTime(units.substr(key.size()));
  } catch (const std::invalid_argument& e) {
    f.fail(std::string("variable 'time': ") + e.what());
  }
}

/// Values equal to missing_value or _FillValue, or beyond 1e37, become NaN.
void clean(const NetcdfInput& f, const char* var, std::vector<double>* v) {
  double missing = 1e38, fill = 1e38;
  f.numberAttribute(var, "missing_value", &missing);
  f.numberAttribute(var, "_FillValue", &fill);
  for (double& x : *v)
    if (!std::isfinite(x) || x == missing || x == fill || std::fabs(x) > 1e37) x = kNaN;
}

void checkProfiles(const NetcdfInput& f, const SadcpProfiles& s) {
  for (std::size_t k = 0; k < s.time.size(); ++k) {
    if (!std::isfinite(s.time[k]))
      f.fail("variable 'time': profile " + std::to_string(k) + " has no time");
    if (!isPlausibleMeasurementTime(s.time[k]))
      f.fail("variable 'time': profile " + std::to_string(k) + " " + implausibleTimeText(s.time[k]));
    if (k > 0 && !(s.time[k] > s.time[k - 1]))
      f.fail("variable 'time': profile " + std::to_string(k) + " (" + isoTime(s.time[k]) +
             ") is not after profile " + std::to_string(k - 1) + " (" + isoTime(s.time[k - 1]) +
             "): profiles must be in time order");
  }
  for (std::size_t k = 0; k < s.lat.size(); ++k)
    if ((std::isfinite(s.lat[k]) && std::fabs(s.lat[k]) > 90) ||
        (std::isfinite(s.lon[k]) && std::fabs(s.lon[k]) > 360))
      f.fail("variables lat, lon: profile " + std::to_string(k) + " at (" + numberText(s.lat[k]) +
             ", " + numberText(s.lon[k]) + ") is not a position in degrees");
  for (std::size_t i = 0; i < s.depth.size(); ++i)
    if (std::isfinite(s.depth[i]) && (s.depth[i] < -10 || s.depth[i] > kMaxDepthM))
      f.fail("variable 'depth': profile " + std::to_string(i / std::max<std::size_t>(s.cells, 1)) +
             ", cell " + std::to_string(i % std::max<std::size_t>(s.cells, 1)) + " is " +
             numberText(s.depth[i]) + " m, not a depth in metres");
  requireSomeVelocity(s.u, s.v, f.name() + ": variables u, v");
  checkVelocityMagnitudes(s.u, s.v, f.name() + ": variables u, v", kMaxMedianSpeedMs,
                          kMaxVelocityMs, kMinMedianSpeedMs);
}

SadcpProfiles readCodas(const NetcdfInput& f) {
  SadcpProfiles s;
  s.source = f.name();
  if (!f.hasDimension("time")) f.fail("no dimension 'time' (not CODAS short form)");
  if (!f.hasDimension("depth_cell")) f.fail("no dimension 'depth_cell' (not CODAS short form)");
  s.cells = f.dimension("depth_cell");
  const double origin = timeOrigin(f);
  s.time = f.read("time", {"time"});
  for (double& t : s.time) t = origin + t * kSecondsPerDay;
  for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"lon", &s.lon},
                           {"lat", &s.lat}}) {
    *dst = f.read(name, {"time"});
    clean(f, name, dst);
  }
  for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"depth", &s.depth},
                           {"u", &s.u}, {"v", &s.v}}) {
    *dst = f.read(name, {"time", "depth_cell"});
    clean(f, name, dst);
  }
  scaleVelocityToMetersPerSecond(f, "u", &s.u);
  scaleVelocityToMetersPerSecond(f, "v", &s.v);
  if (f.hasVariable("pflag")) {
    const std::vector<double> flags = f.read("pflag", {"time", "depth_cell"});
    for (std::size_t i = 0; i < flags.size(); ++i)
      if (flags[i] != 0) s.u[i] = s.v[i] = kNaN;
  }
  checkProfiles(f, s);
  return s;
}
}  // namespace

SadcpProfiles readCodasNetcdf(const std::string& path) {
  return readCodas(NetcdfInput::open(path));
}

SadcpProfiles readCodasNetcdfMemory(const std::string& name, const void* data, std::size_t size) {
  return readCodas(NetcdfInput::fromMemory(name, data, size));
}

void writeCodasNetcdf(const SadcpProfiles& s, const std::string& cruise_id,
                      const std::string& path, NetcdfFormat format) {
  const NetcdfLock netcdf_lock;
  NetcdfOutput file(path, format);
  try {
    NcGroup& f = file.root();
    const std::size_t T = s.profiles(), C = s.cells;
    const NcDim dt = f.addDim("time", T);
    const NcDim dc = f.addDim("depth_cell", C);
    int year = 1970;
    if (T) utcCivil(s.time.front(), &year, nullptr, nullptr, nullptr, nullptr, nullptr);
    const double origin = utcSeconds(year, 1, 1);
    char units[64];
    std::snprintf(units, sizeof units, "days since %04d-01-01 00:00:00", year);
    f.putAtt("featureType", "trajectoryProfile");
    f.putAtt("Conventions", "COARDS");
    f.putAtt("title", "Shipboard ADCP velocity profiles");
    f.putAtt("cruise_id", cruise_id);
    f.putAtt("sonar", "simulated");
    f.putAtt("software", "compasscal " COMPASSCAL_VERSION);
    NcVar traj = f.addVar("trajectory", ncInt);
    traj.putAtt("standard_name", "trajectory_id");
    int one = 1;
    traj.putVar(&one);
    NcVar tv = f.addVar("time", ncDouble, dt);
    tv.putAtt("long_name", "Decimal day");
    tv.putAtt("units", units);
    tv.putAtt("standard_name", "time");
    std::vector<double> dd(T);
    for (std::size_t k = 0; k < T; ++k) dd[k] = (s.time[k] - origin) / kSecondsPerDay;
    if (T) tv.putVar(dd.data());
    auto put1 = [&](const char* name, const std::vector<double>& v, const char* units_,
                    const char* ln, const char* sn) {
      NcVar x = f.addVar(name, ncDouble, dt);
      x.putAtt("missing_value", ncDouble, 1e38);
      x.putAtt("long_name", ln);
      x.putAtt("units", units_);
      if (sn) x.putAtt("standard_name", sn);
      std::vector<double> w(v);
      for (double& e : w)
        if (!std::isfinite(e)) e = 1e38;
      if (T) x.putVar(w.data());
    };
    put1("lon", s.lon, "degrees_east", "Longitude", "longitude");
    put1("lat", s.lat, "degrees_north", "Latitude", "latitude");
    auto put2 = [&](const char* name, const std::vector<double>& v, const char* units_,
                    const char* ln) {
      NcVar x = f.addVar(name, ncFloat, {dt, dc});
      x.putAtt("missing_value", ncFloat, 1e38f);
      x.putAtt("long_name", ln);
      x.putAtt("units", units_);
      std::vector<float> w(v.size());
      for (std::size_t i = 0; i < v.size(); ++i)
        w[i] = std::isfinite(v[i]) ? static_cast<float>(v[i]) : 1e38f;
      if (T && C) x.putVar(w.data());
      return x;
    };
    put2("depth", s.depth, "meter", "Depth").putAtt("positive", "down");
    put2("u", s.u, "meter second-1", "Zonal velocity component");
    put2("v", s.v, "meter second-1", "Meridional velocity component");
    NcVar pf = f.addVar("pflag", ncByte, {dt, dc});
    pf.putAtt("long_name", "Editing flags");
    pf.putAtt("C_format", "%d");
    std::vector<signed char> flags(T * C, 0), pg(T * C, -1);
    for (std::size_t i = 0; i < T * C; ++i) {
      const bool good = std::isfinite(s.u[i]) && std::isfinite(s.v[i]);
      flags[i] = good ? 0 : 1;  // CODAS: non-zero = flagged
      pg[i] = good ? 100 : -1;
    }
    if (T && C) pf.putVar(flags.data());
    NcVar pgv = f.addVar("pg", ncByte, {dt, dc});
    pgv.putAtt("missing_value", ncByte, static_cast<signed char>(-1));
    pgv.putAtt("long_name", "Percent good pings");
    if (T && C) pgv.putVar(pg.data());
    // ship velocity over ground from the positions (centred differences)
    std::vector<double> us(T, 1e38), vs(T, 1e38);
    for (std::size_t k = 0; k < T; ++k) {
      const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < T ? k + 1 : k;
      if (a == b || !std::isfinite(s.lat[a]) || !std::isfinite(s.lat[b]) ||
          !(s.time[b] - s.time[a] > 0) || s.time[b] - s.time[a] > 1800)
        continue;
      const Complex d = geodesicDisplacement(s.lat[a], s.lon[a], s.lat[b], s.lon[b]) /
                        (s.time[b] - s.time[a]);
      us[k] = d.real();
      vs[k] = d.imag();
    }
    for (auto [name, v, ln] : {std::tuple<const char*, std::vector<double>*, const char*>{
                                   "uship", &us, "Ship zonal velocity component"},
                               {"vship", &vs, "Ship meridional velocity component"}}) {
      NcVar x = f.addVar(name, ncFloat, dt);
      x.putAtt("missing_value", ncFloat, 1e38f);
      x.putAtt("long_name", ln);
      x.putAtt("units", "meter second-1");
      std::vector<float> fv(v->begin(), v->end());
      if (T) x.putVar(fv.data());
    }
  } catch (const exceptions::NcException& e) {
    throw netcdfWriteError(path, e);
  }
  file.commit();
}

}  // namespace compasscal
