#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <netcdf>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_input.h"
#include "compasscal/io/velocity_units.h"

namespace compasscal {

using namespace netCDF;

void writeLadcpNetcdf(const LadcpStationFile& data, const std::string& path,
                      NetcdfFormat format) {
  const LadcpCast& c = data.cast;
  const NetcdfLock netcdf_lock;
  NetcdfOutput file(path, format);
  try {
    NcGroup& f = file.root();
    const NcDim dt = f.addDim("time", c.ensembles());
    const NcDim db = f.addDim("bin", c.bins());
    f.putAtt("Conventions", "CF-1.8");
    f.putAtt("compasscal_layout", "ladcp-ensembles-1");
    f.putAtt("title", "LADCP ensembles of one cast (compasscal)");
    f.putAtt("station", NcType::nc_INT, data.station);
    f.putAtt("head", c.head);
    f.putAtt("looks_down", NcType::nc_INT, c.looks_down ? 1 : 0);
    f.putAtt("source", c.source);
    f.putAtt("velocity_reference",
             "water velocity relative to the package; earth coordinates computed "
             "with the measured heading; magnetic north (declination not applied)");
    auto var1 = [&](const char* name, const std::vector<double>& v, const char* units,
                    const char* long_name) {
      NcVar x = f.addVar(name, ncDouble, dt);
      x.putAtt("units", units);
      x.putAtt("long_name", long_name);
      x.putVar(v.data());
    };
    var1("time", c.time, "seconds since 1970-01-01 00:00:00 UTC", "ensemble time");
    var1("depth", c.depth, "m", "package depth, positive down");
    var1("heading", c.heading, "degree",
         "measured heading, clockwise from magnetic north");
    var1("pitch", c.pitch, "degree", "pitch");
    var1("roll", c.roll, "degree", "roll");
    NcVar bd = f.addVar("bin_distance", ncDouble, db);
    bd.putAtt("units", "m");
    bd.putAtt("long_name", "vertical distance of the bin centre from the transducer");
    bd.putVar(c.bin_distance.data());
    const float nanf = std::numeric_limits<float>::quiet_NaN();
    auto var2 = [&](const char* name, const std::vector<double>& v, const char* ln) {
      NcVar x = f.addVar(name, ncFloat, {dt, db});
      x.setFill(true, nanf);
      x.putAtt("units", "m s-1");
      x.putAtt("long_name", ln);
      std::vector<float> fv(v.begin(), v.end());
      if (!fv.empty()) x.putVar(fv.data());
    };
    var2("u", c.u, "eastward water velocity relative to the package (magnetic east)");
    var2("v", c.v, "northward water velocity relative to the package (magnetic north)");
    var2("w", c.w, "upward water velocity relative to the package");
  } catch (const exceptions::NcException& e) {
    throw netcdfWriteError(path, e);
  }
  file.commit();
}

namespace {

/// Bounds of a plausible cast (docs/design.md §13).
constexpr double kMaxPackageDepthM = 12000;  ///< deeper than any ocean
constexpr double kMaxBinDistanceM = 1000;    ///< farther than any ADCP reaches
constexpr double kMaxMedianSpeedMs = 2.5;    ///< relative to the package
constexpr double kMaxVelocityMs = 20;        ///< beyond any ADCP's ambiguity velocity

/// Refuse a length whose units are not metres.
void requireMetres(const NetcdfInput& f, const char* var) {
  const std::string u = f.textAttribute(var, "units");
  if (!u.empty() && u != "m" && u != "meter" && u != "meters" && u != "metre" && u != "metres")
    f.fail(std::string("variable '") + var + "': units " + quotedText(u) + ", expected m");
}

/// Seconds since 1970 of time(j): the units attribute may give another
/// origin ("seconds since ..." or "days since ..."); absent means ours.
void convertTime(const NetcdfInput& f, std::vector<double>* t) {
  const std::string u = f.textAttribute("time", "units");
  if (u.empty()) return;
  double scale = 0;
  std::string origin;
  for (auto [prefix, s] : {std::pair<const char*, double>{"seconds since ", 1.0},
                           {"days since ", kSecondsPerDay}})
    if (u.compare(0, std::strlen(prefix), prefix) == 0) {
      scale = s;
      origin = u.substr(std::strlen(prefix));
    }
  if (scale == 0) f.fail("variable 'time': units " + quotedText(u, 60) + " are not 'seconds since ...'");
  double t0 = 0;
  try {
    t0 = parseIsoTime(origin);
  } catch (const std::invalid_argument& e) {
    f.fail("variable 'time': units " + quotedText(u, 60) + ": " + e.what());
  }
  for (double& x : *t) x = t0 + x * scale;
}

void checkCast(const NetcdfInput& f, const LadcpCast& c) {
  for (std::size_t j = 0; j < c.time.size(); ++j) {
    if (!std::isfinite(c.time[j]))
      f.fail("variable 'time': ensemble " + std::to_string(j) + " has no time");
    if (!isPlausibleMeasurementTime(c.time[j]))
      f.fail("variable 'time': ensemble " + std::to_string(j) + " " + implausibleTimeText(c.time[j]));
    if (j > 0 && !(c.time[j] > c.time[j - 1]))
      f.fail("variable 'time': ensemble " + std::to_string(j) + " (" + numberText(c.time[j]) +
             " s) is not after ensemble " + std::to_string(j - 1) + " (" +
             numberText(c.time[j - 1]) + " s): ensembles must be in time order");
  }
  for (std::size_t j = 0; j < c.depth.size(); ++j)
    if (std::isfinite(c.depth[j]) && std::fabs(c.depth[j]) > kMaxPackageDepthM)
      f.fail("variable 'depth': ensemble " + std::to_string(j) + " is " + numberText(c.depth[j]) +
             " m deep, beyond any ocean (" + numberText(kMaxPackageDepthM) + " m)");
  for (std::size_t j = 0; j < c.heading.size(); ++j)
    if (std::isfinite(c.heading[j]) && std::fabs(c.heading[j]) > 360)
      f.fail("variable 'heading': ensemble " + std::to_string(j) + " is " +
             numberText(c.heading[j]) + ", not a heading in degrees");
  for (std::size_t b = 0; b < c.bin_distance.size(); ++b)
    if (!(c.bin_distance[b] > 0 && c.bin_distance[b] < kMaxBinDistanceM))
      f.fail("variable 'bin_distance': bin " + std::to_string(b) + " is " +
             numberText(c.bin_distance[b]) + " m, expected 0 < distance < " +
             numberText(kMaxBinDistanceM) + " m");
  checkVelocityMagnitudes(c.u, c.v, f.name() + ": variables u, v", kMaxMedianSpeedMs,
                          kMaxVelocityMs, 0);
  checkVelocityMagnitudes(c.w, c.w, f.name() + ": variable w", kMaxVelocityMs, kMaxVelocityMs, 0);
}

LadcpStationFile readLadcp(const NetcdfInput& f) {
  LadcpStationFile out;
  LadcpCast& c = out.cast;
  f.dimension("time");
  f.dimension("bin");
  c.time = f.read("time", {"time"});
  convertTime(f, &c.time);
  c.depth = f.read("depth", {"time"});
  requireMetres(f, "depth");
  c.heading = f.read("heading", {"time"});
  c.pitch = f.read("pitch", {"time"});
  c.roll = f.read("roll", {"time"});
  c.bin_distance = f.read("bin_distance", {"bin"});
  requireMetres(f, "bin_distance");
  for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"u", &c.u},
                           {"v", &c.v}, {"w", &c.w}}) {
    *dst = f.read(name, {"time", "bin"});
    scaleVelocityToMetersPerSecond(f, name, dst);
  }
  checkCast(f, c);
  double station = 0;
  if (!f.numberAttribute("", "station", &station))
    f.fail("missing global attribute 'station'");
  if (!(station >= 0 && station <= 1e9 && station == std::floor(station)))
    f.fail("global attribute 'station' is " + numberText(station) + ", not a station number");
  out.station = static_cast<int>(station);
  const std::string head = f.textAttribute("", "head");
  if (!head.empty()) {
    if (head != "down" && head != "up")
      f.fail("global attribute 'head' is " + quotedText(head) + ", expected down or up");
    c.head = head;
  }
  double looks = 1;
  if (f.numberAttribute("", "looks_down", &looks)) c.looks_down = looks != 0;
  c.source = f.name();
  return out;
}

}  // namespace

LadcpStationFile readLadcpNetcdf(const std::string& path) {
  return readLadcp(NetcdfInput::open(path));
}

LadcpStationFile readLadcpNetcdfMemory(const std::string& name, const void* data,
                                       std::size_t size) {
  return readLadcp(NetcdfInput::fromMemory(name, data, size));
}

}  // namespace compasscal
