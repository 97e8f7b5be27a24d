#include <cmath>
#include <functional>
#include <limits>
#include <netcdf>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_input.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"
#include "compasscal/app/cruise_run.h"

namespace compasscal {

using namespace netCDF;

namespace {

/// CF's standard name of a velocity variable: eastward for the u ones
/// (u, u_orig, ladcp_u_hard_iron, sadcp_u, ...), northward for the v ones.
const char* velocityStandardName(const std::string& name) {
  const bool east = name[0] == 'u' || name.find("_u") != std::string::npos;
  return east ? "eastward_sea_water_velocity" : "northward_sea_water_velocity";
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The file being written: its dimensions and the stations it holds (those
/// in the joint fit), K depth cells of dz metres.
struct CorrectedFile {
  const CruiseResult& R;
  NcGroup& f;
  std::vector<const StationResult*> st;
  std::size_t K = 0;
  double dz = 0;
  NcDim ds, dc, dd;

  CorrectedFile(const CruiseResult& result, NcGroup& file) : R(result), f(file) {
    dz = R.config.reduction.depth_cell_m;
    for (const auto& s : R.stations)
      if (s.in_joint) {
        st.push_back(&s);
        K = std::max(K, s.profile_joint.size());
        if (s.profile_dz > 0) dz = s.profile_dz;
      }
    ds = f.addDim("station", st.size());
    dc = f.addDim("cast", 3);
    dd = f.addDim("depth", K);
  }

  void putGlobalAttributes() {
    f.putAtt("Conventions", "CF-1.8");
    // one profile per station (CF 9: the orthogonal multidimensional
    // representation, the station variable its profile_id)
    f.putAtt("featureType", "profile");
    f.putAtt("title", "LADCP velocities corrected by the compasscal joint fit (u, v, ladcp_u, "
                      "ladcp_v), the hard-iron fit (*_hard_iron) and the recommended model "
                      "(*_recommended, named per station in recommended_model)");
    f.putAtt("cruise", R.config.cruise);
    f.putAtt("software", "compasscal " COMPASSCAL_VERSION);
    f.putAtt("heading_correction",
             "C = a cos(theta_M) + b sin(theta_M); w_true = w_measured * exp(-i C)");
    f.putAtt("hard_iron_correction",
             "C = asin((b_r cos(theta_M) + b_f sin(theta_M)) / H), the hard-iron fit's field "
             "(b_f, b_r) against the horizontal Earth field H (variables *_hard_iron; a dual-head "
             "run turns each head's data by its own head's field)");
    f.putAtt("cast_names", "down up mean");
  }

  /// One value per station; units nullptr for none (a station number),
  /// standard_name nullptr where CF has none.
  NcVar putStation(const char* name, NcType t, const std::function<double(const StationResult&)>& g,
                   const char* units, const char* ln, const char* standard_name = nullptr) {
    NcVar x = f.addVar(name, t, ds);
    if (standard_name) x.putAtt("standard_name", standard_name);
    if (units) x.putAtt("units", units);
    x.putAtt("long_name", ln);
    std::vector<double> v;
    for (const auto* s : st) v.push_back(g(*s));
    if (!st.empty()) x.putVar(v.data());
    return x;
  }

  void putStationVariables() {
    using S = const StationResult&;
    putStation("station", ncInt, [](S s) { return s.number; }, nullptr, "station number")
        .putAtt("cf_role", "profile_id");
    NcVar t = putStation("time", ncDouble, [](S s) { return s.reduction.t_start; },
                         "seconds since 1970-01-01 00:00:00 UTC", "cast start", "time");
    t.putAtt("calendar", "standard");
    t.putAtt("axis", "T");
    putStation("lat", ncDouble, [](S s) { return s.reduction.lat; }, "degrees_north",
               "latitude at cast start", "latitude");
    putStation("lon", ncDouble, [](S s) { return s.reduction.lon; }, "degrees_east",
               "longitude at cast start", "longitude");
    putStation("declination", ncDouble, [](S s) { return s.declination_deg; }, "degree",
               "declination applied (east positive)");
    putStation("a", ncDouble, [](S s) { return s.joint.a_deg; }, "degree",
               "joint fit cosine coefficient of C(theta_M)");
    putStation("b", ncDouble, [](S s) { return s.joint.b_deg; }, "degree",
               "joint fit sine coefficient of C(theta_M)");
    putStation("a_sd", ncDouble, [](S s) { return s.joint.sa_deg; }, "degree",
               "standard deviation of a");
    putStation("b_sd", ncDouble, [](S s) { return s.joint.sb_deg; }, "degree",
               "standard deviation of b");
  }

  /// One velocity per station and virtual cast (NaN where the cast failed).
  void putPerCast(const std::string& name, const std::function<double(const StationResult&, int)>& g,
                  const std::string& ln) {
    NcVar x = f.addVar(name, ncDouble, {ds, dc});
    x.putAtt("standard_name", velocityStandardName(name));
    x.putAtt("units", "m s-1");
    x.putAtt("long_name", ln);
    x.putAtt("coordinates", "time lat lon");
    x.setFill(true, kNaN);
    std::vector<double> v;
    for (const auto* s : st)
      for (int w = 0; w < 3; ++w) v.push_back(s->reduction.cast_ok[w] ? g(*s, w) : kNaN);
    if (!st.empty()) x.putVar(v.data());
  }

  /// The LADCP virtual cast under a model: its misfit plus the SADCP.
  void putLadcp(const std::string& suffix, FitModel model, const std::string& how) {
    const int mi = static_cast<int>(model);
    putPerCast("ladcp_u" + suffix, [&](const StationResult& s, int w) {
      return (s.misfit[mi][w] + s.reduction.cast[w].sadcp).real(); },
               "LADCP eastward velocity of the virtual cast, " + how);
    putPerCast("ladcp_v" + suffix, [&](const StationResult& s, int w) {
      return (s.misfit[mi][w] + s.reduction.cast[w].sadcp).imag(); },
               "LADCP northward velocity of the virtual cast, " + how);
  }

  void putVirtualCasts() {
    putCastNames();
    putPerCast("sadcp_u", [](const StationResult& s, int w) { return s.reduction.cast[w].sadcp.real(); },
               "SADCP eastward velocity of the virtual cast");
    putPerCast("sadcp_v", [](const StationResult& s, int w) { return s.reduction.cast[w].sadcp.imag(); },
               "SADCP northward velocity of the virtual cast");
    putLadcp("_orig", FitModel::kOrig, "uncorrected");
    putLadcp("", FitModel::kJoint, "joint-corrected");
    if (R.hasHardIron()) putLadcp("_hard_iron", FitModel::kHardIron, "hard-iron-corrected");
    if (R.choice.done) {
      putLadcp("_recommended", FitModel::kRecommended,
               "corrected by the recommended model (stations.csv best_model)");
      putRecommendedModel();
    }
  }

  /// Which model *_recommended is at each station (stations.csv
  /// best_model; "" where the station has none).
  void putRecommendedModel() {
    NcVar x = f.addVar("recommended_model", ncString, ds);
    x.putAtt("long_name", "the model choice's recommended model, whose correction the "
                          "*_recommended variables carry");
    // (the file's stations, in_joint ones: until 2026-12-25 every station of
    // the run, which put the names of a cruise with a skipped station one
    // place off from there on)
    std::vector<const char*> p;
    for (const StationResult* s : st) p.push_back(s->best.ok ? s->best.model.c_str() : "");
    if (!p.empty()) x.putVar(p.data());
  }

  /// The virtual cast of each index of the cast dimension, as a variable
  /// (the global attribute cast_names says the same).
  void putCastNames() {
    NcVar x = f.addVar("cast_name", ncString, dc);
    x.putAtt("long_name", "virtual cast of each index of the cast dimension");
    const char* names[3] = {"down", "up", "mean"};
    x.putVar(names);
  }

  /// One profile component per station and depth cell.
  void putProfile(const char* name, std::vector<Complex> StationResult::*profile, bool east,
                  const char* ln) {
    NcVar x = f.addVar(name, ncDouble, {ds, dd});
    x.putAtt("standard_name", velocityStandardName(name));
    x.putAtt("units", "m s-1");
    x.putAtt("long_name", ln);
    x.putAtt("coordinates", "time lat lon depth");
    x.setFill(true, kNaN);
    const std::size_t n = st.size();
    std::vector<double> v(n * K, kNaN);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = st[i]->*profile;
      for (std::size_t k = 0; k < p.size() && k < K; ++k)
        v[i * K + k] = east ? p[k].real() : p[k].imag();
    }
    if (n && K) x.putVar(v.data());
  }

  void putProfiles() {
    NcVar dv = f.addVar("depth", ncDouble, dd);
    dv.putAtt("standard_name", "depth");
    dv.putAtt("units", "m");
    dv.putAtt("positive", "down");
    dv.putAtt("axis", "Z");
    std::vector<double> depth(K);
    for (std::size_t k = 0; k < K; ++k) depth[k] = k * dz;
    if (K) dv.putVar(depth.data());
    using SR = StationResult;
    putProfile("u", &SR::profile_joint, true, "eastward ocean velocity, LADCP joint-corrected");
    putProfile("v", &SR::profile_joint, false, "northward ocean velocity, LADCP joint-corrected");
    putProfile("u_orig", &SR::profile_orig, true, "eastward ocean velocity, LADCP uncorrected");
    putProfile("v_orig", &SR::profile_orig, false, "northward ocean velocity, LADCP uncorrected");
    if (R.hasHardIron()) {
      putProfile("u_hard_iron", &SR::profile_hard_iron, true,
                 "eastward ocean velocity, LADCP hard-iron-corrected");
      putProfile("v_hard_iron", &SR::profile_hard_iron, false,
                 "northward ocean velocity, LADCP hard-iron-corrected");
    }
    if (R.choice.done) {
      putProfile("u_recommended", &SR::profile_recommended, true,
                 "eastward ocean velocity, LADCP corrected by the recommended model");
      putProfile("v_recommended", &SR::profile_recommended, false,
                 "northward ocean velocity, LADCP corrected by the recommended model");
    }
  }
};

}  // namespace

void writeCorrectedNetcdf(const CruiseResult& R, const std::string& path) {
  const NetcdfLock netcdf_lock;
  NetcdfOutput file(path, NetcdfFormat::kNetcdf4);
  try {
    CorrectedFile out(R, file.root());
    out.putGlobalAttributes();
    out.putStationVariables();
    out.putVirtualCasts();
    out.putProfiles();
  } catch (const exceptions::NcException& e) {
    throw netcdfWriteError(path, e);
  }
  file.commit();
}

}  // namespace compasscal
