// compasscal: stations.nc, the station table as CF-1.8 netCDF (see
// stations_netcdf.h).
#include "compasscal/report/stations_netcdf.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <netcdf>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_input.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"

namespace compasscal {

namespace {

bool parseNumber(const std::string& s, double* x) {
  char* end = nullptr;
  *x = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}

/// A column's attributes from the table, or from its cells when absent.
ColumnAttributes attributesOf(const std::vector<ColumnAttributes>& table, const CsvTable& t,
                              std::size_t col) {
  const std::string& name = t.columns[col];
  for (const ColumnAttributes& a : table)
    if (a.name == name) return a;
  ColumnAttributes a{name, "", name, ColumnKind::kReal};
  for (const auto& row : t.rows) {
    double x;
    if (!row[col].empty() && !parseNumber(row[col], &x)) a.kind = ColumnKind::kText;
  }
  return a;
}

}  // namespace

void writeStationsNetcdf(const CsvTable& t, const std::vector<ColumnAttributes>& table,
                         const std::string& cruise, const std::string& path) {
  using namespace netCDF;
  const std::size_t n = t.rows.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const NetcdfLock netcdf_lock;
  NetcdfOutput file(path, NetcdfFormat::kNetcdf4);
  try {
    NcGroup& f = file.root();
    const NcDim ds = f.addDim("station", n);
    f.putAtt("Conventions", "CF-1.8");
    f.putAtt("featureType", "point");
    f.putAtt("title", "compasscal station table of cruise " + cruise);
    f.putAtt("source", "compasscal " COMPASSCAL_VERSION ", from " + t.source);
    f.putAtt("heading_correction_convention",
             "C = theta_actual - theta_measured; C = a cos(theta) + b sin(theta) or "
             "asin((b_r cos(theta) + b_f sin(theta)) / H)");
    for (std::size_t col = 0; col < t.columns.size(); ++col) {
      const ColumnAttributes at = attributesOf(table, t, col);
      const std::string& name = at.name;
      if (at.kind == ColumnKind::kText) {
        NcVar x = f.addVar(name, ncString, ds);
        x.putAtt("long_name", at.long_name);
        if (name != "station") x.putAtt("coordinates", "time lat lon");
        std::vector<const char*> p(n);
        for (std::size_t i = 0; i < n; ++i) p[i] = t.rows[i][col].c_str();
        if (n) x.putVar(p.data());
        continue;
      }
      std::vector<double> v(n, nan);
      for (std::size_t i = 0; i < n; ++i) {
        const std::string& s = t.rows[i][col];
        if (s.empty()) continue;
        if (at.kind == ColumnKind::kTime) {
          v[i] = parseIsoTime(s);
        } else if (!parseNumber(s, &v[i])) {
          throw std::runtime_error(t.source + ": line " + std::to_string(i + 2) + ", column " +
                                   name + ": '" + s + "' is not a number");
        }
      }
      if (name == "station") {
        std::vector<int> k(n);
        for (std::size_t i = 0; i < n; ++i) k[i] = static_cast<int>(std::lround(v[i]));
        NcVar x = f.addVar(name, ncInt, ds);
        x.putAtt("long_name", at.long_name);  // (no cf_role: CF's point data have no instance id)
        if (n) x.putVar(k.data());
        continue;
      }
      NcVar x = f.addVar(name, ncDouble, ds);
      x.setFill(true, nan);
      if (!at.units.empty()) x.putAtt("units", at.units);
      if (at.kind == ColumnKind::kTime) {
        x.putAtt("standard_name", "time");
        x.putAtt("calendar", "standard");
        x.putAtt("axis", "T");
      }
      x.putAtt("long_name", at.long_name);
      if (name == "lat") x.putAtt("standard_name", "latitude");
      else if (name == "lon") x.putAtt("standard_name", "longitude");
      else if (name != "time") x.putAtt("coordinates", "time lat lon");
      if (n) x.putVar(v.data());
    }
  } catch (const std::exception& e) {
    throw netcdfWriteError(path, e);
  }
  file.commit();
}

}  // namespace compasscal
