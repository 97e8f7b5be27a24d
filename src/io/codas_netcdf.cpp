#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/netcdf_lock.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <netcdf>
#include <stdexcept>
#include <tuple>

#include "compasscal/io/atomic_file.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/geodesy.h"

namespace compasscal {

using namespace netCDF;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Seconds since 1970 of the origin in "days since YYYY-MM-DD[ hh:mm:ss]".
double timeOrigin(const std::string& units, const std::string& path) {
  const std::string key = "days since ";
  if (units.compare(0, key.size(), key) != 0)
    throw std::runtime_error(path + ": variable time: units '" + units +
                             "' are not 'days since ...'");
  return parseIsoTime(units.substr(key.size()));
}

double missingOf(const NcVar& v, double fallback) {
  for (const char* n : {"missing_value", "_FillValue"}) {
    try {
      NcVarAtt a = v.getAtt(n);
      if (!a.isNull()) {
        double x;
        a.getValues(&x);
        return x;
      }
    } catch (const exceptions::NcException&) {
    }
  }
  return fallback;
}

void clean(std::vector<double>* v, double missing) {
  for (double& x : *v)
    if (!std::isfinite(x) || x == missing || std::fabs(x) > 1e37) x = kNaN;
}
}  // namespace

SadcpProfiles readCodasNetcdf(const std::string& path) {
  SadcpProfiles s;
  s.source = path;
  std::string where = "opening";
  const NetcdfLock netcdf_lock;
  try {
    NcFile f(path, NcFile::read);
    where = "dimension time";
    NcDim dt = f.getDim("time");
    if (dt.isNull()) throw std::runtime_error(path + ": no dimension 'time' (not CODAS short form)");
    where = "dimension depth_cell";
    NcDim dc = f.getDim("depth_cell");
    if (dc.isNull()) throw std::runtime_error(path + ": no dimension 'depth_cell' (not CODAS short form)");
    const std::size_t T = dt.getSize(), C = dc.getSize();
    s.cells = C;
    auto need = [&](const char* name) {
      where = std::string("variable ") + name;
      NcVar v = f.getVar(name);
      if (v.isNull()) throw std::runtime_error(path + ": missing variable '" + std::string(name) + "'");
      return v;
    };
    NcVar tv = need("time");
    std::string units;
    tv.getAtt("units").getValues(units);
    const double origin = timeOrigin(units, path);
    s.time.resize(T);
    if (T) tv.getVar(s.time.data());
    for (double& t : s.time) t = origin + t * kSecondsPerDay;
    for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"lon", &s.lon},
                             {"lat", &s.lat}}) {
      NcVar v = need(name);
      dst->resize(T);
      if (T) v.getVar(dst->data());
      clean(dst, missingOf(v, 1e38));
    }
    for (auto [name, dst] : {std::pair<const char*, std::vector<double>*>{"depth", &s.depth},
                             {"u", &s.u}, {"v", &s.v}}) {
      NcVar v = need(name);
      if (v.getDimCount() != 2)
        throw std::runtime_error(path + ": variable '" + std::string(name) +
                                 "' is not (time, depth_cell)");
      dst->resize(T * C);
      if (T && C) v.getVar(dst->data());
      clean(dst, missingOf(v, 1e38));
    }
    NcVar pf = f.getVar("pflag");
    if (!pf.isNull()) {
      where = "variable pflag";
      std::vector<signed char> flags(T * C);
      if (T && C) pf.getVar(flags.data());
      for (std::size_t i = 0; i < T * C; ++i)
        if (flags[i] != 0) s.u[i] = s.v[i] = kNaN;
    }
  } catch (const exceptions::NcException& e) {
    throw std::runtime_error(path + ": cannot read CODAS netCDF (" + where + "): " + e.what());
  }
  return s;
}

void writeCodasNetcdf(const SadcpProfiles& s, const std::string& cruise_id,
                      const std::string& path) {
  const std::string tmp = temporaryPathFor(path);
  const NetcdfLock netcdf_lock;
  try {
    NcFile f(tmp, NcFile::replace, NcFile::nc4);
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
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write netCDF: " + e.what());
  }
  commitTemporary(tmp, path);
}

}  // namespace compasscal
