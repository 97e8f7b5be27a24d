// compasscal: stations.nc, the station table as CF-1.8 netCDF (see
// stations_netcdf.h).
#include "compasscal/report/stations_netcdf.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <netcdf>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

const std::map<std::string, ColumnAttributes>& fixedColumns() {
  static const std::map<std::string, ColumnAttributes> m = {
      {"station", {"1", "station number"}},
      {"time", {"seconds since 1970-01-01T00:00:00Z", "time of the cast start"}},
      {"lat", {"degrees_north", "ship latitude at the cast start"}},
      {"lon", {"degrees_east", "ship longitude at the cast start"}},
      {"segment", {"", "compass segment"}},
      {"declination_deg", {"degree", "magnetic declination applied (east positive)"}},
      {"H_nT", {"nT", "horizontal component of Earth's magnetic field at the cast"}},
      {"ensembles", {"1", "LADCP ensembles used"}},
      {"max_depth_m", {"m", "maximum package depth"}},
      {"package_turns", {"1", "net turns of the measured heading during the cast"}},
      {"flow_past_package_ms", {"m s-1", "mean speed of the water past the package"}},
      {"const_deg", {"degree", "heading-independent offset c, closed form per station"}},
      {"const_scan_deg", {"degree", "heading-independent offset from the 0-360 degree scan"}},
      {"grid_a_deg", {"degree", "grid search a (cosine coefficient) after the running mean"}},
      {"grid_b_deg", {"degree", "grid search b (sine coefficient) after the running mean"}},
      {"grid_station_a_deg", {"degree", "grid search a, the station's own minimum"}},
      {"grid_station_b_deg", {"degree", "grid search b, the station's own minimum"}},
      {"grid_contrast_cm_s", {"cm s-1", "rise of the grid error within two grid steps"}},
      {"joint_a_deg", {"degree", "joint fit a (cosine coefficient of C)"}},
      {"joint_b_deg", {"degree", "joint fit b (sine coefficient of C)"}},
      {"joint_sa_deg", {"degree", "standard deviation of joint_a_deg"}},
      {"joint_sb_deg", {"degree", "standard deviation of joint_b_deg"}},
      {"joint_rho", {"1", "correlation of joint_a_deg and joint_b_deg"}},
      {"joint_amp_deg", {"degree", "joint fit amplitude of C"}},
      {"joint_amp_sd_deg", {"degree", "standard deviation of joint_amp_deg"}},
      {"joint_phase_deg", {"degree", "joint fit phase phi of amp cos(theta - phi)"}},
      {"joint_phase_sd_deg", {"degree", "standard deviation of joint_phase_deg"}},
      {"joint_const_deg", {"degree", "heading-independent offset, joint fit"}},
      {"joint_const_sd_deg", {"degree", "standard deviation of joint_const_deg"}},
      {"joint_note", {"", "joint fit note"}},
      {"hard_iron_bf_nT", {"nT", "hard-iron field, package forward component"}},
      {"hard_iron_br_nT", {"nT", "hard-iron field, package starboard component"}},
      {"hard_iron_bf_sd_nT", {"nT", "standard deviation of hard_iron_bf_nT"}},
      {"hard_iron_br_sd_nT", {"nT", "standard deviation of hard_iron_br_nT"}},
      {"hard_iron_rho", {"1", "correlation of hard_iron_bf_nT and hard_iron_br_nT"}},
      {"truth_a_deg", {"degree", "simulated true a (first harmonic)"}},
      {"truth_b_deg", {"degree", "simulated true b (first harmonic)"}},
      {"ctd_lag_s", {"s", "LADCP-CTD clock lag, t_ctd = t_ladcp + lag"}},
      {"ctd_lag_correlation", {"1", "correlation of the vertical velocities at the lag"}},
      {"up_minus_down_heading_deg", {"degree", "mean up-head minus down-head heading"}},
      {"up_minus_down_harmonic_deg", {"degree", "first-harmonic amplitude of up minus down heading"}},
      {"osc_a_deg", {"degree", "heading-oscillation evidence a"}},
      {"osc_b_deg", {"degree", "heading-oscillation evidence b"}},
      {"osc_sa_deg", {"degree", "standard deviation of osc_a_deg"}},
      {"osc_sb_deg", {"degree", "standard deviation of osc_b_deg"}},
      {"osc_ensembles", {"1", "ensembles of the heading-oscillation evidence"}},
      {"skipped", {"", "reason the station was skipped (empty: used)"}},
  };
  return m;
}

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

bool parseNumber(const std::string& s, double* x) {
  char* end = nullptr;
  *x = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}

}  // namespace

ColumnAttributes stationColumnAttributes(const std::string& c) {
  const auto& m = fixedColumns();
  const auto it = m.find(c);
  if (it != m.end()) return it->second;
  // CAST_sadcp_u_cm_s, CAST_sigma_cm_s, CAST_MODEL_COMP_cm_s
  static const std::map<std::string, std::string> kCast = {
      {"down", "down-cast (first minutes)"}, {"up", "up-cast (last minutes)"},
      {"mean", "mean cast (whole cast)"}};
  static const std::map<std::string, std::string> kModel = {
      {"orig", "uncorrected"}, {"const", "heading-independent offset"},
      {"grid", "grid-search sinusoid"}, {"joint", "joint-fit sinusoid"},
      {"hard_iron", "hard-iron model"}, {"truth", "true correction"}};
  const std::size_t u = c.find('_');
  if (u != std::string::npos && kCast.count(c.substr(0, u)) && endsWith(c, "_cm_s")) {
    const std::string cast = kCast.at(c.substr(0, u));
    const std::string rest = c.substr(u + 1, c.size() - u - 1 - 5);
    if (rest == "sadcp_u") return {"cm s-1", "SADCP eastward velocity, " + cast};
    if (rest == "sadcp_v") return {"cm s-1", "SADCP northward velocity, " + cast};
    if (rest == "sigma") return {"cm s-1", "standard error of the SADCP velocity, " + cast};
    for (const auto& kv : kModel)
      for (const char* comp : {"du", "dv", "mag"})
        if (rest == kv.first + "_" + comp)
          return {"cm s-1", std::string(comp == std::string("du")   ? "LADCP - SADCP u"
                                        : comp == std::string("dv") ? "LADCP - SADCP v"
                                                                    : "|LADCP - SADCP|") +
                                ", " + cast + ", " + kv.second};
  }
  // columns added later: units from the name's suffix
  static const std::pair<const char*, const char*> kSuffix[] = {
      {"_deg", "degree"}, {"_nT", "nT"}, {"_cm_s", "cm s-1"}, {"_ms", "m s-1"},
      {"_m_s", "m s-1"}, {"_m", "m"}, {"_s", "s"}};
  for (const auto& s : kSuffix)
    if (endsWith(c, s.first)) return {s.second, c};
  return {"", c};
}

void writeStationsNetcdf(const CsvTable& t, const std::string& cruise, const std::string& path) {
  using namespace netCDF;
  const std::size_t n = t.rows.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::string tmp = temporaryPathFor(path);
  try {
    NcFile f(tmp, NcFile::replace, NcFile::nc4);
    const NcDim ds = f.addDim("station", n);
    f.putAtt("Conventions", "CF-1.8");
    f.putAtt("featureType", "point");
    f.putAtt("title", "compasscal station table of cruise " + cruise);
    f.putAtt("source", "compasscal " COMPASSCAL_VERSION ", from " + t.source);
    f.putAtt("heading_correction_convention",
             "C = theta_actual - theta_measured; C = a cos(theta) + b sin(theta) or "
             "asin((b_r cos(theta) + b_f sin(theta)) / H)");
    for (const std::string& c : t.columns) {
      const ColumnAttributes at = stationColumnAttributes(c);
      std::vector<double> v(n, nan);
      bool numeric = c != "segment" && c != "joint_note" && c != "skipped";
      if (c == "time") {
        for (std::size_t i = 0; i < n; ++i)
          if (!t.rows[i][t.column(c)].empty()) v[i] = parseIsoTime(t.rows[i][t.column(c)]);
      } else if (numeric) {
        for (std::size_t i = 0; i < n && numeric; ++i) {
          const std::string& s = t.rows[i][t.column(c)];
          if (!s.empty() && !parseNumber(s, &v[i])) numeric = false;
        }
      }
      if (c == "station") {
        std::vector<int> k(n);
        for (std::size_t i = 0; i < n; ++i) k[i] = static_cast<int>(std::lround(v[i]));
        NcVar x = f.addVar(c, ncInt, ds);
        x.putAtt("long_name", at.long_name);
        x.putAtt("cf_role", "timeseries_id");
        if (n) x.putVar(k.data());
        continue;
      }
      if (!numeric) {
        NcVar x = f.addVar(c, ncString, ds);
        x.putAtt("long_name", at.long_name);
        std::vector<const char*> p(n);
        for (std::size_t i = 0; i < n; ++i) p[i] = t.rows[i][t.column(c)].c_str();
        if (n) x.putVar(p.data());
        continue;
      }
      NcVar x = f.addVar(c, ncDouble, ds);
      x.setFill(true, nan);
      if (!at.units.empty()) x.putAtt("units", at.units);
      x.putAtt("long_name", at.long_name);
      if (c == "time") {
        x.putAtt("standard_name", "time");
        x.putAtt("calendar", "standard");
        x.putAtt("axis", "T");
      } else if (c == "lat") {
        x.putAtt("standard_name", "latitude");
      } else if (c == "lon") {
        x.putAtt("standard_name", "longitude");
      } else if (c != "station") {
        x.putAtt("coordinates", "time lat lon");
      }
      if (n) x.putVar(v.data());
    }
    f.close();
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write netCDF: " + e.what());
  }
  commitTemporary(tmp, path);
}

}  // namespace compasscal
