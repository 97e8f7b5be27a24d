#include "compasscal/app/cruise_run.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "compasscal/io/codas_netcdf.h"
#include "compasscal/solvers/grid_search.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/core/navigation.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/gps_csv.h"
#include "compasscal/io/sadcp_mat.h"

namespace compasscal {

const char* modelName(FitModel m) {
  switch (m) {
    case FitModel::kOrig: return "orig";
    case FitModel::kConstant: return "heading_independent";
    case FitModel::kGrid: return "heading_dependent_grid";
    case FitModel::kJoint: return "heading_dependent_joint";
    case FitModel::kHardIron: return "hard_iron";
    case FitModel::kTruth: return "truth";
    default: return "?";
  }
}

int CruiseResult::skipped() const {
  int n = 0;
  for (const auto& s : stations) n += s.skipped;
  return n;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// A progress line on stderr: rewritten in place on a terminal, every 25%
/// as separate lines otherwise.
class Progress {
 public:
  Progress(bool on, std::string what, int total)
      : on_(on), what_(std::move(what)), total_(total), tty_(::isatty(2)) {}
  void step(int done) {
    if (!on_ || total_ <= 0) return;
    const int pct = 100 * done / total_;
    if (tty_) {
      std::fprintf(stderr, "\r%s: %d/%d stations (%d%%)", what_.c_str(), done, total_, pct);
      if (done == total_) std::fprintf(stderr, "\n");
    } else if (pct / 25 != last_ / 25 || done == total_) {
      std::fprintf(stderr, "%s: %d/%d stations (%d%%)\n", what_.c_str(), done, total_, pct);
    }
    last_ = pct;
  }

 private:
  bool on_;
  std::string what_;
  int total_, last_ = -1;
  bool tty_;
};

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<const VirtualCast*> fitCasts(const StationResult& s, const CruiseConfig& c) {
  std::vector<const VirtualCast*> out;
  for (CastWindow w : c.fit_casts) {
    const int i = static_cast<int>(w);
    if (s.reduction.cast_ok[i]) out.push_back(&s.reduction.cast[i]);
  }
  return out;
}

void assignSegment(StationResult* st, const CruiseConfig& c) {
  st->segment_index = c.segmentOf(st->number);
  if (c.segments.empty()) st->segment = "all";
  else if (st->segment_index >= 0) st->segment = c.segments[st->segment_index].name;
  if (st->segment_index < 0 && !st->skipped) {
    st->skipped = true;
    st->skip_reason = "station " + std::to_string(st->number) + " is in no compass segment";
  }
}

}  // namespace

StationHardIronField stationHardIronField(const CruiseResult& R, const StationResult& st) {
  StationHardIronField f;
  if (st.hard_iron_walk) {
    f = {true, st.hard_iron_bf_nT, st.hard_iron_br_nT, st.hard_iron_bf_sd_nT,
         st.hard_iron_br_sd_nT, st.hard_iron_rho};
  } else if (R.hard_iron_done && st.in_joint && st.segment_index >= 0 &&
             st.segment_index < static_cast<int>(R.hard_iron.segment.size())) {
    const HardIronSegmentFit& g = R.hard_iron.segment[st.segment_index];
    f = {true, g.bf_nT, g.br_nT, g.sbf_nT, g.sbr_nT, g.rho};
  }
  return f;
}

bool stationHardIronModel(const CruiseResult& R, const StationResult& st, HeadingModel* model) {
  const StationHardIronField f = stationHardIronField(R, st);
  if (!f.ok || !(st.H_nT > 0)) return false;
  const HeadingModel m = HeadingModel::hardIron(f.bf_nT, f.br_nT, st.H_nT);
  if (!m.valid()) return false;
  *model = m;
  return true;
}

CruiseResult runCruise(const CruiseConfig& config, const RunOptions& options) {
  CruiseResult R;
  R.config = config;
  double t_read = 0, t_reduce = 0;
  const ReductionSettings& rs = config.reduction;
  std::map<int, TruthRow> truth;

  SimulatedCruise sim;  // kept for the corrected profiles (simulated runs)
  SadcpProfiles sadcp_file;
  Navigation nav_file;
  if (config.simulate) {
    auto t0 = Clock::now();
    Progress pg(options.progress, "simulate", config.scenario.totalStations());
    sim = simulateCruise(config.scenario, [&](int d, int) { pg.step(d); });
    t_read = since(t0);
    for (const auto& row : sim.truth) truth[row.station] = row;
    const Navigation& nav = sim.navigation;
    std::unique_ptr<MagneticField> sim_field;
    if (!(config.scenario.fixed_H_nT > 0))
      sim_field = std::make_unique<MagneticField>(config.scenario.magnetic_model,
                                                  config.scenario.magnetic_path);
    t0 = Clock::now();
    Progress pr(options.progress, "reduce", static_cast<int>(sim.stations.size()));
    for (std::size_t k = 0; k < sim.stations.size(); ++k) {
      StationResult st;
      st.number = sim.stations[k].number;
      st.source = "simulated";
      st.declination_deg = sim.truth[k].declination_deg;
      {
        const LadcpCast& c0 = sim.stations[k].cast;
        double la, lo;
        if (config.scenario.fixed_H_nT > 0)
          st.H_nT = config.scenario.fixed_H_nT;
        else if (!c0.time.empty() && nav.positionAt(c0.time.front(), rs.nav_max_gap_s, &la, &lo))
          st.H_nT = sim_field->at(c0.time.front(), la, lo).horizontal_nT;
      }
      st.reduction = reduceStation(sim.stations[k].cast, st.declination_deg, nav, sim.sadcp, rs);
      if (!st.reduction.ok) {
        st.skipped = true;
        st.skip_reason = st.reduction.reason;
      }
      assignSegment(&st, config);
      R.stations.push_back(std::move(st));
      pr.step(static_cast<int>(k + 1));
    }
    t_reduce = since(t0);
  } else {
    auto t0 = Clock::now();
    sadcp_file = config.sadcp_format == "codas_mat"
                     ? readSadcpMat(config.sadcp_file, SadcpMatOptions{config.sadcp_year, "adp"})
                     : readCodasNetcdf(config.sadcp_file);
    const SadcpProfiles& sadcp = sadcp_file;
    if (config.navigation == "csv") {
      nav_file = readGpsCsv(config.navigation_file);
    } else if (config.navigation == "ctd") {
      // per station, from each CTD file's latitude/longitude columns (below)
    } else {
      nav_file = navigationFromSadcp(sadcp);
      if (nav_file.fixes.empty())
        throw std::runtime_error(config.sadcp_file + ": no valid positions for navigation");
    }
    const Navigation& nav = nav_file;
    std::unique_ptr<MagneticField> field;
    if (config.declination_from_model)
      field = std::make_unique<MagneticField>(config.magnetic_model, config.magnetic_path);
    t_read += since(t0);
    const bool raw = config.ladcp_format == "pd0";
    const std::size_t count = raw ? config.raw_stations.size() : config.ladcp_files.size();
    Progress pr(options.progress, "read+reduce", static_cast<int>(count));
    for (std::size_t i = 0; i < count; ++i) {
      StationResult st;
      auto tr = Clock::now();
      LadcpCast cast;
      LadcpCast second;
      bool has_second = false;
      Navigation ctd_nav;
      try {
        if (raw) {
          const RawStationSpec& spec = config.raw_stations[i];
          st.number = spec.station;
          st.source = config.raw.head == "up" ? spec.up : spec.down;
          RawStation rs_ = loadRawStation(spec, config.raw);
          st.raw_loaded = true;
          st.lag_s = rs_.lag_s;
          st.lag_correlation = rs_.lag_correlation;
          st.heads = rs_.heads;
          st.has_comparison = rs_.has_comparison;
          st.comparison = rs_.comparison;
          st.warnings = rs_.warnings;
          if (config.navigation == "ctd") {
            ctd_nav = navigationFromCtd(rs_.ctd);
            if (ctd_nav.fixes.empty())
              throw std::runtime_error(spec.ctd + ": navigation ctd, but the file has no "
                                       "latitude/longitude columns with valid values");
          }
          cast = std::move(rs_.cast);
          has_second = rs_.has_second;
          if (has_second) second = std::move(rs_.second);
        } else {
          st.source = config.ladcp_files[i];
          LadcpStationFile file = readLadcpNetcdf(st.source);
          st.number = file.station;
          cast = std::move(file.cast);
        }
      } catch (const std::exception& e) {
        st.skipped = true;
        st.skip_reason = e.what();
        if (!raw) st.number = -1;
        R.warnings.push_back("skipped " + st.source + ": " + e.what());
        R.stations.push_back(std::move(st));
        t_read += since(tr);
        pr.step(static_cast<int>(i + 1));
        continue;
      }
      t_read += since(tr);
      auto t1 = Clock::now();
      const Navigation& snav = config.navigation == "ctd" ? ctd_nav : nav;
      // declination at the cast's start position
      st.declination_deg = config.declination_deg;
      if (field && cast.ensembles() > 0) {
        double lat, lon;
        const double t_start = cast.time.front();
        if (snav.positionAt(t_start, rs.nav_max_gap_s, &lat, &lon)) {
          try {
            const MagneticElements me = field->at(t_start, lat, lon);
            st.declination_deg = me.declination_deg;
            st.H_nT = me.horizontal_nT;
          } catch (const std::exception& e) {
            st.skipped = true;
            st.skip_reason = e.what();
          }
        } else {
          st.skipped = true;
          st.skip_reason = "no position at the cast start (declination unknown): " +
                           snav.whyNoPosition(t_start, rs.nav_max_gap_s);
        }
      }
      if (!st.skipped) {
        st.reduction = reduceStation(cast, st.declination_deg, snav, sadcp, rs,
                                     has_second ? &second : nullptr);
        if (!st.reduction.ok) {
          st.skipped = true;
          st.skip_reason = st.reduction.reason;
        }
      }
      assignSegment(&st, config);
      R.stations.push_back(std::move(st));
      t_reduce += since(t1);
      pr.step(static_cast<int>(i + 1));
    }
  }
  R.timings_s["read"] = t_read;
  R.timings_s["reduce"] = t_reduce;

  // truth
  const std::string truth_file = !options.truth_file.empty() ? options.truth_file : config.truth_file;
  if (!truth_file.empty()) {
    truth.clear();
    for (const auto& row : readTruthCsv(truth_file)) truth[row.station] = row;
  }
  for (auto& st : R.stations) {
    auto it = truth.find(st.number);
    // a truth table of another cruise must not lend its rows: the cast
    // start must agree with the truth's to an hour
    if (it != truth.end() && !truth_file.empty() && !st.skipped && st.reduction.ok &&
        !(std::fabs(it->second.time - st.reduction.t_start) < 3600))
      throw std::runtime_error(truth_file + ": station " + std::to_string(st.number) +
                               " starts at " + isoTime(it->second.time) + " in the truth table but " +
                               isoTime(st.reduction.t_start) +
                               " in the cruise: a truth table of another cruise?");
    if (it != truth.end()) {
      st.has_truth = true;
      st.truth = it->second;
      R.has_truth = true;
    }
  }

  // heading-independent constant offset, per station
  auto t0 = Clock::now();
  for (auto& st : R.stations) {
    if (st.skipped) continue;
    const auto casts = fitCasts(st, config);
    st.constant = fitConstantOffset(casts);
    st.constant_scan = scanConstantOffset(casts, config.constant.scan_step_deg);
  }
  R.timings_s["constant"] = since(t0);

  // grid, then the running mean within each segment
  t0 = Clock::now();
  {
    std::vector<ErrorGrid> grids(R.stations.size());
    Progress pg(options.progress, "grid", static_cast<int>(R.stations.size()));
    for (std::size_t k = 0; k < R.stations.size(); ++k) {
      StationResult& st = R.stations[k];
      if (!st.skipped) {
        grids[k] = stationErrorGrid(fitCasts(st, config), config.grid.range_deg,
                                    config.grid.step_deg);
        gridMinimum(grids[k], &st.grid_station_a_deg, &st.grid_station_b_deg, nullptr);
        st.grid_contrast_ms = gridContrast(grids[k]);
      }
      pg.step(static_cast<int>(k + 1));
    }
    const int nseg = config.segments.empty() ? 1 : static_cast<int>(config.segments.size());
    for (int sgi = 0; sgi < nseg; ++sgi) {
      std::vector<std::size_t> idx;
      for (std::size_t k = 0; k < R.stations.size(); ++k)
        if (!R.stations[k].skipped && R.stations[k].segment_index == sgi) idx.push_back(k);
      std::vector<const ErrorGrid*> seg;
      for (std::size_t k : idx) seg.push_back(&grids[k]);
      std::vector<double> a, b;
      runningMeanMinimum(seg, config.grid.running_mean, &a, &b);
      for (std::size_t m = 0; m < idx.size(); ++m) {
        R.stations[idx[m]].grid_a_deg = a[m];
        R.stations[idx[m]].grid_b_deg = b[m];
      }
    }
  }
  R.timings_s["grid"] = since(t0);

  // the joint fit of the whole cruise
  t0 = Clock::now();
  if (config.joint_enabled) {
    std::vector<JointStation> js;
    std::vector<std::size_t> idx;
    for (std::size_t k = 0; k < R.stations.size(); ++k) {
      StationResult& st = R.stations[k];
      if (st.skipped) continue;
      JointStation j;
      j.segment = st.segment_index;
      j.time_days = st.reduction.t_start / kSecondsPerDay;
      j.casts = fitCasts(st, config);
      j.start_a_deg = st.grid_a_deg;
      j.start_b_deg = st.grid_b_deg;
      const HeadingOscillation& osc = st.reduction.oscillation;
      if (osc.ok) {
        j.has_oscillation = true;
        j.osc_a_deg = osc.a_deg;
        j.osc_b_deg = osc.b_deg;
        for (int i = 0; i < 3; ++i) j.osc_info[i] = osc.info[i];
      }
      std::string why;
      if (!jointFitUsable(j, &why)) {
        st.skipped = true;
        st.skip_reason = "excluded from the fits: " + why;
        continue;
      }
      st.in_joint = true;
      js.push_back(j);
      idx.push_back(k);
    }
    R.joint = fitJointSinusoid(js, config.joint);
    std::vector<JointStation> jc = js;
    for (std::size_t m = 0; m < jc.size(); ++m) {
      jc[m].start_a_deg = R.stations[idx[m]].constant.c_deg;
      jc[m].start_b_deg = 0;
    }
    R.joint_constant = fitJointConstant(jc, config.joint);
    for (std::size_t m = 0; m < idx.size(); ++m) {
      R.stations[idx[m]].joint = R.joint.station[m];
      R.stations[idx[m]].joint_constant = R.joint_constant.station[m];
      R.stations[idx[m]].joint_note = R.joint.station[m].covariance_note;
    }
    if (!R.joint.converged)
      R.warnings.push_back("joint fit did not converge: " + R.joint.termination);
  }
  // the physical fit: one spurious field per segment against each station's H
  if (config.hard_iron_enabled && config.joint_enabled) {
    const int nseg = config.segments.empty() ? 1 : static_cast<int>(config.segments.size());
    std::vector<HardIronStation> hs;
    std::vector<double> sbf(nseg, 0), sbr(nseg, 0), cnt(nseg, 0);
    for (const auto& st : R.stations) {
      if (!st.in_joint || !(st.H_nT > 0)) continue;
      HardIronStation h;
      h.segment = st.segment_index;
      h.H_nT = st.H_nT;
      h.casts = fitCasts(st, config);
      hs.push_back(h);
      // first order: b = b_f/H, a = b_r/H (radians)
      sbf[h.segment] += st.joint.b_deg * kDegToRad * st.H_nT;
      sbr[h.segment] += st.joint.a_deg * kDegToRad * st.H_nT;
      ++cnt[h.segment];
    }
    if (hs.empty()) {
      R.hard_iron_note = "no station has the Earth's horizontal field H (give a magnetic model)";
    } else {
      for (int g = 0; g < nseg; ++g)
        if (cnt[g] > 0) {
          sbf[g] /= cnt[g];
          sbr[g] /= cnt[g];
        }
      R.hard_iron = fitHardIron(hs, nseg, sbf, sbr, config.hard_iron);
      R.hard_iron_done = true;
      if (!R.hard_iron.converged)
        R.warnings.push_back("hard-iron fit did not converge: " + R.hard_iron.termination);
      if (config.hard_iron.walk_nT_per_sqrt_day > 0 || config.hard_iron.walk_auto) {
        // a field of its own per station: random walk in nT, started at the
        // segment's field
        std::vector<JointStation> js;
        std::vector<StationResult*> who;
        for (auto& st : R.stations) {
          if (!st.in_joint || !(st.H_nT > 0)) continue;
          JointStation j;
          j.segment = st.segment_index;
          j.time_days = st.reduction.t_start / kSecondsPerDay;
          j.casts = fitCasts(st, config);
          j.H_nT = st.H_nT;
          // start at the segment's field, kept inside |b| < 0.9 H so that the
          // first evaluation is valid at every station
          double bf = R.hard_iron.segment[j.segment].bf_nT, br = R.hard_iron.segment[j.segment].br_nT;
          const double q = std::hypot(bf, br) / (0.9 * st.H_nT);
          if (q > 1) {
            bf /= q;
            br /= q;
          }
          j.start_a_deg = bf;
          j.start_b_deg = br;
          js.push_back(j);
          who.push_back(&st);
        }
        JointFitSettings ws = config.joint;
        ws.heading_oscillation = false;  // its evidence is in degrees of (a, b)
        ws.loss = config.hard_iron.loss;
        ws.loss_scale_cm_s = config.hard_iron.loss_scale_cm_s;
        ws.auto_q = config.hard_iron.walk_auto;
        ws.q_candidates_deg = config.hard_iron.walk_candidates_nT;  // nT per sqrt(day)
        ws.q_deg = config.hard_iron.walk_nT_per_sqrt_day;           // nT per sqrt(day)
        ws.zero_prior_deg = 50000.0;                        // nT: a weak prior
        ws.drift_prior = config.hard_iron.drift_nT_per_day; // nT per day (0: none)
        ws.start_from_grid = true;    // start_* = the segment's field ...
        ws.noise_from_start = false;  // ... which is not a per-station optimum
        R.hard_iron_walk = fitJointHardIron(js, ws);
        for (std::size_t m = 0; m < who.size(); ++m) {
          StationResult& st = *who[m];
          const JointStationFit& f = R.hard_iron_walk.station[m];
          st.hard_iron_walk = true;
          st.hard_iron_bf_nT = f.a_deg;
          st.hard_iron_br_nT = f.b_deg;
          st.hard_iron_bf_sd_nT = f.sa_deg;
          st.hard_iron_br_sd_nT = f.sb_deg;
          st.hard_iron_rho = f.rho;
        }
        if (!R.hard_iron_walk.converged)
          R.warnings.push_back("hard-iron random-walk fit did not converge: " +
                               R.hard_iron_walk.termination);
      }
    }
  }
  R.timings_s["hard_iron"] = R.hard_iron.seconds + R.hard_iron_walk.seconds;
  R.timings_s["joint"] = R.joint.seconds;            // the sinusoid fit
  R.timings_s["joint_constant"] = R.joint_constant.seconds;
  R.timings_s["joint_total"] = since(t0);

  // misfits per model and virtual cast
  for (auto& st : R.stations) {
    for (auto& row : st.misfit) row.fill(Complex(kNaN, kNaN));
    if (st.skipped) continue;
    for (int w = 0; w < 3; ++w) {
      if (!st.reduction.cast_ok[w]) continue;
      const VirtualCast& vc = st.reduction.cast[w];
      st.misfit[int(FitModel::kOrig)][w] = vc.evaluateConstant(0.0) - vc.sadcp;
      st.misfit[int(FitModel::kConstant)][w] = vc.evaluateConstant(st.constant.c_deg) - vc.sadcp;
      st.misfit[int(FitModel::kGrid)][w] = vc.evaluateSinusoid(st.grid_a_deg, st.grid_b_deg) - vc.sadcp;
      if (st.in_joint)
        st.misfit[int(FitModel::kJoint)][w] =
            vc.evaluateSinusoid(st.joint.a_deg, st.joint.b_deg) - vc.sadcp;
      HeadingModel hi;
      if (st.in_joint && stationHardIronModel(R, st, &hi))
        st.misfit[int(FitModel::kHardIron)][w] = vc.evaluate(hi) - vc.sadcp;
      if (st.has_truth) st.misfit[int(FitModel::kTruth)][w] = vc.evaluate(st.truth.model()) - vc.sadcp;
    }
  }
  // corrected upper-ocean profiles: reprocess each cast with the joint
  // correction, with the hard-iron model, and without any, for comparison
  t0 = Clock::now();
  if (config.joint_enabled) {
    const Navigation& nav = config.simulate ? sim.navigation : nav_file;
    std::size_t sim_index = 0;
    for (auto& st : R.stations) {
      const LadcpCast* cast = nullptr;
      const LadcpCast* second = nullptr;
      LadcpStationFile file;
      RawStation raw_again;
      Navigation station_nav;
      if (config.simulate) {
        while (sim_index < sim.stations.size() && sim.stations[sim_index].number != st.number)
          ++sim_index;
        if (sim_index < sim.stations.size()) cast = &sim.stations[sim_index].cast;
      } else if (st.in_joint) {
        try {
          if (config.ladcp_format == "pd0") {
            for (const auto& spec : config.raw_stations)
              if (spec.station == st.number) raw_again = loadRawStation(spec, config.raw);
            file.cast = std::move(raw_again.cast);
            if (raw_again.has_second) second = &raw_again.second;
            if (config.navigation == "ctd") station_nav = navigationFromCtd(raw_again.ctd);
          } else {
            file = readLadcpNetcdf(st.source);
          }
          cast = &file.cast;
        } catch (const std::exception& e) {
          st.joint_note += std::string(" profile not written: ") + e.what();
        }
      }
      if (!st.in_joint || !cast) continue;
      try {
        const CastPlan plan =
            planCast(*cast, config.navigation == "ctd" ? station_nav : nav, rs);
        // the station's hard-iron model (its own field, else its segment's)
        HeadingModel hi;
        const bool has_hi = stationHardIronModel(R, st, &hi);
        for (int which = 0; which < 3; ++which) {
          if (which == 2 && !has_hi) continue;
          const HeadingModel m = which == 0   ? HeadingModel::none()
                                 : which == 1 ? HeadingModel::sinusoid(st.joint.a_deg, st.joint.b_deg)
                                              : hi;
          ShearProfile prof;
          Complex U0;
          processCast(*cast, st.declination_deg, m, plan, rs, &prof, &U0, second);
          std::vector<Complex>& out = which == 0   ? st.profile_orig
                                      : which == 1 ? st.profile_joint
                                                   : st.profile_hard_iron;
          const int last = std::max(prof.last_node[0], prof.last_node[1]);
          const int first = std::min(prof.first_node[0], prof.first_node[1]);
          out.assign(std::max(0, last + 1), Complex(kNaN, kNaN));
          for (int k = first; k <= last; ++k) {
            const double z = k * prof.dz;
            out[k] = U0 + 0.5 * (prof.at(0, z) + prof.at(1, z));
          }
          st.profile_dz = prof.dz;
        }
      } catch (const std::exception& e) {
        st.joint_note += std::string(" profile not computed: ") + e.what();
      }
    }
  }
  R.timings_s["profiles"] = since(t0);
  computeTable1(&R);
  return R;
}

void computeTable1(CruiseResult* R) {
  R->table1.clear();
  // 95% coverage: Mahalanobis distance^2 of the truth below the
  // chi-square(2) 95% point 5.991, for the joint sinusoid's (a, b) and for
  // the hard-iron walk's field (b_f, b_r) against a simulated spurious field
  auto inside95 = [](double dx, double dy, double sx, double sy, double rho) {
    const double sxx = sx * sx, syy = sy * sy, sxy = rho * sx * sy;
    const double d2 = (syy * dx * dx - 2 * sxy * dx * dy + sxx * dy * dy) / (sxx * syy - sxy * sxy);
    return d2 <= 5.991464547;
  };
  R->joint_coverage95 = R->hard_iron_coverage95 = kNaN;
  R->joint_coverage_stations = R->hard_iron_coverage_stations = 0;
  if (R->has_truth && R->config.joint_enabled) {
    int n = 0, in = 0, nh = 0, inh = 0;
    for (const auto& st : R->stations) {
      if (!st.in_joint || !st.has_truth) continue;
      if (std::isfinite(st.joint.sa_deg)) {
        ++n;
        in += inside95(st.truth.a_deg - st.joint.a_deg, st.truth.b_deg - st.joint.b_deg,
                       st.joint.sa_deg, st.joint.sb_deg, st.joint.rho);
      }
      if (st.hard_iron_walk && st.truth.from_field && std::isfinite(st.hard_iron_bf_sd_nT)) {
        ++nh;
        inh += inside95(st.truth.bf_nT - st.hard_iron_bf_nT, st.truth.br_nT - st.hard_iron_br_nT,
                        st.hard_iron_bf_sd_nT, st.hard_iron_br_sd_nT, st.hard_iron_rho);
      }
    }
    if (n) R->joint_coverage95 = static_cast<double>(in) / n;
    if (nh) R->hard_iron_coverage95 = static_cast<double>(inh) / nh;
    R->joint_coverage_stations = n;
    R->hard_iron_coverage_stations = nh;
  }
  R->ab_errors.clear();
  const CruiseConfig& c = R->config;
  std::vector<std::string> names;
  if (c.segments.empty()) names.push_back("all");
  for (const auto& s : c.segments) names.push_back(s.name);
  for (int sgi = 0; sgi < static_cast<int>(names.size()); ++sgi) {
    for (int w : {2, 0, 1}) {
      for (int m = 0; m < static_cast<int>(FitModel::kCount); ++m) {
        if (m == int(FitModel::kTruth) && !R->has_truth) continue;
        if (m == int(FitModel::kJoint) && !c.joint_enabled) continue;
        if (m == int(FitModel::kHardIron) && !R->hard_iron_done) continue;
        Table1Row row;
        row.segment = names[sgi];
        row.cast = static_cast<CastWindow>(w);
        row.model = static_cast<FitModel>(m);
        double su = 0, sv = 0, sm = 0, qu = 0, qv = 0;
        for (const auto& st : R->stations) {
          if (st.skipped || st.segment_index != sgi) continue;
          const Complex d = st.misfit[m][w] * 100.0;  // cm/s
          if (!std::isfinite(d.real())) continue;
          ++row.n;
          su += d.real();
          sv += d.imag();
          sm += std::abs(d);
          qu += d.real() * d.real();
          qv += d.imag() * d.imag();
        }
        if (row.n == 0) {
          row.mean_u = row.mean_v = row.mean_mag = row.rms_u = row.rms_v = kNaN;
        } else {
          row.mean_u = su / row.n;
          row.mean_v = sv / row.n;
          row.mean_mag = sm / row.n;
          row.rms_u = std::sqrt(qu / row.n);
          row.rms_v = std::sqrt(qv / row.n);
        }
        R->table1.push_back(row);
      }
    }
    if (R->has_truth) {
      // grid, joint, and the physical fit's first harmonic (docs/design.md §4)
      for (int est = 0; est < 3; ++est) {
        if (est == 1 && !c.joint_enabled) continue;
        if (est == 2 && !R->hard_iron_done) continue;
        AbError e;
        e.segment = names[sgi];
        e.estimator = est == 0 ? "grid" : est == 1 ? "joint" : "hard_iron";
        double s = 0;
        for (const auto& st : R->stations) {
          if (st.skipped || st.segment_index != sgi || !st.has_truth) continue;
          if (est >= 1 && !st.in_joint) continue;
          double a = est == 0 ? st.grid_a_deg : st.joint.a_deg;
          double b = est == 0 ? st.grid_b_deg : st.joint.b_deg;
          if (est == 2) {
            HeadingModel m;
            if (!stationHardIronModel(*R, st, &m)) continue;
            firstHarmonic(m, &a, &b);
          }
          ++e.n;
          s += std::pow(a - st.truth.a_deg, 2) + std::pow(b - st.truth.b_deg, 2);
        }
        e.rms_deg = e.n ? std::sqrt(s / e.n) : kNaN;
        R->ab_errors.push_back(e);
      }
    }
  }
}

}  // namespace compasscal
