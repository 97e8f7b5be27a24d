#include <cmath>
#include <functional>
#include <limits>
#include <netcdf>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/app/cruise_run.h"

namespace compasscal {

using namespace netCDF;

void writeCorrectedNetcdf(const CruiseResult& R, const std::string& path) {
  std::vector<const StationResult*> st;
  std::size_t K = 0;
  double dz = R.config.reduction.depth_cell_m;
  for (const auto& s : R.stations)
    if (s.in_joint) {
      st.push_back(&s);
      K = std::max(K, s.profile_joint.size());
      if (s.profile_dz > 0) dz = s.profile_dz;
    }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::string tmp = temporaryPathFor(path);
  const NetcdfLock netcdf_lock;
  try {
    NcFile f(tmp, NcFile::replace, NcFile::nc4);
    const std::size_t n = st.size();
    const NcDim ds = f.addDim("station", n);
    const NcDim dc = f.addDim("cast", 3);
    const NcDim dd = f.addDim("depth", K);
    f.putAtt("Conventions", "CF-1.8");
    f.putAtt("title", "LADCP velocities corrected by the compasscal joint fit");
    f.putAtt("cruise", R.config.cruise);
    f.putAtt("software", "compasscal " COMPASSCAL_VERSION);
    f.putAtt("heading_correction",
             "C = a cos(theta_M) + b sin(theta_M); w_true = w_measured * exp(-i C)");
    f.putAtt("hard_iron_correction",
             "C = asin((b_r cos(theta_M) + b_f sin(theta_M)) / H), the hard-iron fit's field "
             "(b_f, b_r) against the horizontal Earth field H (variables *_hard_iron)");
    f.putAtt("cast_names", "down up mean");
    auto put1 = [&](const char* name, NcType t, const std::vector<double>& v, const char* units,
                    const char* ln) {
      NcVar x = f.addVar(name, t, ds);
      x.putAtt("units", units);
      x.putAtt("long_name", ln);
      if (n) x.putVar(v.data());
    };
    std::vector<double> num, time, lat, lon, a, b, sa, sb, decl;
    for (const auto* s : st) {
      num.push_back(s->number);
      time.push_back(s->reduction.t_start);
      lat.push_back(s->reduction.lat);
      lon.push_back(s->reduction.lon);
      a.push_back(s->joint.a_deg);
      b.push_back(s->joint.b_deg);
      sa.push_back(s->joint.sa_deg);
      sb.push_back(s->joint.sb_deg);
      decl.push_back(s->declination_deg);
    }
    put1("station", ncInt, num, "1", "station number");
    put1("time", ncDouble, time, "seconds since 1970-01-01 00:00:00 UTC", "cast start");
    put1("lat", ncDouble, lat, "degrees_north", "latitude at cast start");
    put1("lon", ncDouble, lon, "degrees_east", "longitude at cast start");
    put1("declination", ncDouble, decl, "degree", "declination applied (east positive)");
    put1("a", ncDouble, a, "degree", "joint fit cosine coefficient of C(theta_M)");
    put1("b", ncDouble, b, "degree", "joint fit sine coefficient of C(theta_M)");
    put1("a_sd", ncDouble, sa, "degree", "standard deviation of a");
    put1("b_sd", ncDouble, sb, "degree", "standard deviation of b");
    auto put2 = [&](const char* name, const std::function<double(const StationResult&, int)>& g,
                    const char* ln) {
      NcVar x = f.addVar(name, ncDouble, {ds, dc});
      x.putAtt("units", "m s-1");
      x.putAtt("long_name", ln);
      x.setFill(true, nan);
      std::vector<double> v;
      for (const auto* s : st)
        for (int w = 0; w < 3; ++w) v.push_back(s->reduction.cast_ok[w] ? g(*s, w) : nan);
      if (n) x.putVar(v.data());
    };
    put2("sadcp_u", [](const StationResult& s, int w) { return s.reduction.cast[w].sadcp.real(); },
         "SADCP eastward velocity of the virtual cast");
    put2("sadcp_v", [](const StationResult& s, int w) { return s.reduction.cast[w].sadcp.imag(); },
         "SADCP northward velocity of the virtual cast");
    // the LADCP virtual cast under a model: its misfit plus the SADCP
    auto putLadcp = [&](const std::string& suffix, FitModel model, const char* how) {
      const int mi = static_cast<int>(model);
      put2(("ladcp_u" + suffix).c_str(), [&](const StationResult& s, int w) {
        return (s.misfit[mi][w] + s.reduction.cast[w].sadcp).real(); },
           (std::string("LADCP eastward velocity of the virtual cast, ") + how).c_str());
      put2(("ladcp_v" + suffix).c_str(), [&](const StationResult& s, int w) {
        return (s.misfit[mi][w] + s.reduction.cast[w].sadcp).imag(); },
           (std::string("LADCP northward velocity of the virtual cast, ") + how).c_str());
    };
    putLadcp("_orig", FitModel::kOrig, "uncorrected");
    putLadcp("", FitModel::kJoint, "joint-corrected");
    if (R.hard_iron_done) putLadcp("_hard_iron", FitModel::kHardIron, "hard-iron-corrected");
    if (R.choice.done)
      putLadcp("_recommended", FitModel::kRecommended,
               "corrected by the recommended model (stations.csv best_model)");
    NcVar dv = f.addVar("depth", ncDouble, dd);
    dv.putAtt("units", "m");
    dv.putAtt("positive", "down");
    std::vector<double> depth(K);
    for (std::size_t k = 0; k < K; ++k) depth[k] = k * dz;
    if (K) dv.putVar(depth.data());
    // which: 0 uncorrected, 1 joint, 2 hard iron, 3 the recommended model
    auto putProfile = [&](const char* name, int which, bool east, const char* ln) {
      NcVar x = f.addVar(name, ncDouble, {ds, dd});
      x.putAtt("units", "m s-1");
      x.putAtt("long_name", ln);
      x.setFill(true, nan);
      std::vector<double> v(n * K, nan);
      for (std::size_t i = 0; i < n; ++i) {
        const auto& p = which == 1   ? st[i]->profile_joint
                        : which == 2 ? st[i]->profile_hard_iron
                        : which == 3 ? st[i]->profile_recommended
                                     : st[i]->profile_orig;
        for (std::size_t k = 0; k < p.size() && k < K; ++k)
          v[i * K + k] = east ? p[k].real() : p[k].imag();
      }
      if (n && K) x.putVar(v.data());
    };
    putProfile("u", 1, true, "eastward ocean velocity, LADCP joint-corrected");
    putProfile("v", 1, false, "northward ocean velocity, LADCP joint-corrected");
    putProfile("u_orig", 0, true, "eastward ocean velocity, LADCP uncorrected");
    putProfile("v_orig", 0, false, "northward ocean velocity, LADCP uncorrected");
    if (R.hard_iron_done) {
      putProfile("u_hard_iron", 2, true, "eastward ocean velocity, LADCP hard-iron-corrected");
      putProfile("v_hard_iron", 2, false, "northward ocean velocity, LADCP hard-iron-corrected");
    }
    if (R.choice.done) {
      putProfile("u_recommended", 3, true, "eastward ocean velocity, LADCP corrected by the recommended model");
      putProfile("v_recommended", 3, false, "northward ocean velocity, LADCP corrected by the recommended model");
    }
  } catch (const exceptions::NcException& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write netCDF: " + e.what());
  }
  commitTemporary(tmp, path);
}

}  // namespace compasscal
