#include "compasscal/app/cruise_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "compasscal/app/station_source.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/solvers/grid_search.h"

namespace compasscal {

const char* modelName(FitModel m) {
  switch (m) {
    case FitModel::kOrig: return "orig";
    case FitModel::kConstant: return "heading_independent";
    case FitModel::kGrid: return "heading_dependent_grid";
    case FitModel::kJoint: return "heading_dependent_joint";
    case FitModel::kHardIron: return "hard_iron";
    case FitModel::kRecommended: return "recommended";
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

/// Head h's segment field of a dual-head run's two-head physical fit.
StationHardIronField headField(const CruiseResult& R, const StationResult& st, int h) {
  const std::vector<HardIronSegmentFit>& seg = R.dual_hard_iron.head[h].segment;
  if (!st.in_joint || st.segment_index < 0 || st.segment_index >= static_cast<int>(seg.size()))
    return {};
  const HardIronSegmentFit& g = seg[st.segment_index];
  return {true, g.bf_nT, g.br_nT, g.sbf_nT, g.sbr_nT, g.rho, g.note};
}

/// The exact hard-iron model of a field at H; false where there is none.
bool fieldModel(const StationHardIronField& f, double H_nT, HeadingModel* model) {
  if (!f.ok || !(H_nT > 0)) return false;
  const HeadingModel m = HeadingModel::hardIron(f.bf_nT, f.br_nT, H_nT);
  if (!m.valid()) return false;
  *model = m;
  return true;
}

}  // namespace

StationHardIronField stationHardIronField(const CruiseResult& R, const StationResult& st) {
  StationHardIronField f;
  if (st.hard_iron_walk) {
    f = {true, st.hard_iron_bf_nT, st.hard_iron_br_nT, st.hard_iron_bf_sd_nT,
         st.hard_iron_br_sd_nT, st.hard_iron_rho, st.hard_iron_note};
  } else if (R.hard_iron_done && st.in_joint && st.segment_index >= 0 &&
             st.segment_index < static_cast<int>(R.hard_iron.segment.size())) {
    const HardIronSegmentFit& g = R.hard_iron.segment[st.segment_index];
    f = {true, g.bf_nT, g.br_nT, g.sbf_nT, g.sbr_nT, g.rho, g.note};
  } else if (R.dual_hard_iron_done) {
    f = headField(R, st, 0);
  }
  return f;
}

StationHardIronField stationUpHardIronField(const CruiseResult& R, const StationResult& st) {
  return R.dual_hard_iron_done && st.has_up_joint ? headField(R, st, 1) : StationHardIronField{};
}

namespace {

/// Where the hard-iron walk starts at a station: its segment's field (nT),
/// scaled inside |b| < 0.9 H so that the first evaluation is valid there;
/// zero where the segment's field is not identifiable.
void hardIronWalkStart(const CruiseResult& R, const StationResult& st, double* bf_nT,
                       double* br_nT) {
  const int g = st.segment_index;
  const bool has = g >= 0 && g < static_cast<int>(R.hard_iron.segment.size());
  const double sbf = has ? R.hard_iron.segment[g].bf_nT : NAN;
  const double sbr = has ? R.hard_iron.segment[g].br_nT : NAN;
  const bool known = std::isfinite(sbf) && std::isfinite(sbr);
  const double bf = known ? sbf : 0.0, br = known ? sbr : 0.0;
  const double q = std::hypot(bf, br) / (0.9 * st.H_nT);
  *bf_nT = q > 1 ? bf / q : bf;
  *br_nT = q > 1 ? br / q : br;
}

}  // namespace

bool stationHardIronModel(const CruiseResult& R, const StationResult& st, HeadingModel* model) {
  return fieldModel(stationHardIronField(R, st), st.H_nT, model);
}

bool stationUpHardIronModel(const CruiseResult& R, const StationResult& st, HeadingModel* model) {
  return fieldModel(stationUpHardIronField(R, st), st.H_nT, model);
}

std::vector<const VirtualCast*> stationFitCasts(const StationResult& s, const CruiseConfig& c) {
  std::vector<const VirtualCast*> out;
  if (!s.decorrelated_casts.empty()) {
    for (const VirtualCast& v : s.decorrelated_casts) out.push_back(&v);
    return out;
  }
  for (CastWindow w : c.fit_casts) {
    const int i = static_cast<int>(w);
    if (s.reduction.cast_ok[i]) out.push_back(&s.reduction.cast[i]);
  }
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<const VirtualCast*> fitCasts(const StationResult& s, const CruiseConfig& c) {
  return stationFitCasts(s, c);
}

/// A configured SADCP file that no station's virtual cast uses: a run
/// warning giving its time span and the casts', when they do not overlap
/// (another cruise, year or clock), or else that no profile lay near a cast.
void warnUnusedSadcp(CruiseResult* R, const SadcpProfiles& sadcp) {
  if (!R->config.use_sadcp || sadcp.profiles() == 0) return;
  double c0 = INFINITY, c1 = -INFINITY;
  for (const StationResult& st : R->stations) {
    if (st.skipped || !st.reduction.ok) continue;
    for (const VirtualCast& vc : st.reduction.cast)
      if (vc.sadcp_profiles > 0) return;
    c0 = std::min(c0, st.reduction.t_start);
    c1 = std::max(c1, st.reduction.t_end);
  }
  if (!(c1 >= c0)) return;  // no station reduced: the skipped list says why
  double s0 = INFINITY, s1 = -INFINITY;
  for (double t : sadcp.time)
    if (std::isfinite(t)) {
      s0 = std::min(s0, t);
      s1 = std::max(s1, t);
    }
  const std::string spans = "the SADCP file " + sadcp.source + " covers " + isoTime(s0) + " to " +
                            isoTime(s1) + ", the casts " + isoTime(c0) + " to " + isoTime(c1);
  if (s1 < c0 || s0 > c1)
    R->warnings.push_back("no station uses the SADCP: " + spans +
                          ": they do not overlap in time (another cruise, year or clock?)");
  else
    R->warnings.push_back("no station uses the SADCP: " + spans +
                          ", but no profile lies within a cast's window and "
                          "virtual_casts.sadcp_max_distance_km (each station's note says why)");
}

/// Stage 1: every station loaded and reduced once; their inputs kept (in
/// station order) for the corrected profiles.
std::vector<StationInput> loadAndReduce(CruiseResult* R, const RunOptions& options,
                                        Navigation* navigation, std::vector<TruthRow>* truth) {
  const CruiseConfig& config = R->config;
  auto t0 = Clock::now();
  std::unique_ptr<StationSource> source = openStationSource(config, options.progress);
  R->timings_s["open"] = since(t0);
  LoadedCruise L = loadStations(source.get(), config, options.threads, config.joint_enabled,
                                options.progress);
  std::vector<StationInput> inputs;
  for (LoadedStation& s : L.stations) {
    R->stations.push_back(std::move(s.result));
    inputs.push_back(std::move(s.input));
  }
  // (an unreadable station is in the skipped list with its reason, not
  // among the warnings as well: until 2026-12-24 it was said twice)
  *navigation = source->navigation();
  *truth = source->truth();
  for (const std::string& w : source->warnings()) R->warnings.push_back(w);
  warnUnusedSadcp(R, source->sadcp());
  R->timings_s["read"] = L.read_s + (config.simulate ? R->timings_s["open"] : 0.0);
  R->timings_s["reduce"] = L.reduce_s;
  R->timings_s["load_reduce"] = L.wall_s;
  return inputs;
}

/// Stage 2: the truth of a simulated cruise (its file overrides the
/// simulator's own).
void attachTruth(CruiseResult* R, const RunOptions& options, const std::vector<TruthRow>& simulated) {
  const std::string& file = !options.truth_file.empty() ? options.truth_file : R->config.truth_file;
  std::map<int, TruthRow> truth;
  for (const auto& row : file.empty() ? simulated : readTruthCsv(file)) truth[row.station] = row;
  for (auto& st : R->stations) {
    auto it = truth.find(st.number);
    if (it == truth.end()) continue;
    // a truth table of another cruise must not lend its rows: the cast
    // start must agree with the truth's to an hour
    if (!file.empty() && !st.skipped && st.reduction.ok &&
        !(std::fabs(it->second.time - st.reduction.t_start) < 3600))
      throw std::runtime_error(file + ": station " + std::to_string(st.number) + " starts at " +
                               isoTime(it->second.time) + " in the truth table but " +
                               isoTime(st.reduction.t_start) +
                               " in the cruise: a truth table of another cruise?");
    st.has_truth = true;
    st.truth = it->second;
    R->has_truth = true;
  }
}

/// Stage 3: the heading-independent constant offset of each station.
void fitConstantOffsets(CruiseResult* R) {
  const auto t0 = Clock::now();
  for (auto& st : R->stations) {
    if (st.skipped) continue;
    const auto casts = fitCasts(st, R->config);
    if (casts.empty()) {  // no SADCP: no constant, no grid (docs/design.md §14)
      st.constant.c_deg = st.constant_scan.c_deg = kNaN;
      st.grid_a_deg = st.grid_b_deg = st.grid_station_a_deg = st.grid_station_b_deg = kNaN;
      st.grid_contrast_ms = kNaN;  // (it read 0.000: a flat grid, where there is none)
      continue;
    }
    st.constant = fitConstantOffset(casts);
    st.constant_scan = scanConstantOffset(casts, R->config.constant.scan_step_deg);
    const std::string w = implausibleConstantWarning(st.constant);
    if (!w.empty()) st.warnings.push_back(w);
  }
  R->timings_s["constant"] = since(t0);
}

/// Stage 4: the paper's grid search, then the running mean within each
/// segment.
void fitGrid(CruiseResult* R, const RunOptions& options) {
  const auto t0 = Clock::now();
  const CruiseConfig& config = R->config;
  std::vector<ErrorGrid> grids(R->stations.size());
  const int n = static_cast<int>(R->stations.size());
  std::mutex progress_mutex;
  int done = 0;
  parallelFor(R->stations.size(), options.threads, [&](std::size_t k) {
    StationResult& st = R->stations[k];
    if (!st.skipped && !fitCasts(st, config).empty()) {
      grids[k] = stationErrorGrid(fitCasts(st, config), config.grid.range_deg, config.grid.step_deg);
      gridMinimum(grids[k], &st.grid_station_a_deg, &st.grid_station_b_deg, nullptr);
      st.grid_contrast_ms = gridContrast(grids[k]);
    }
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (options.progress) options.progress({"grid", done, n});
  });
  for (int g = 0; g < config.segmentCount(); ++g) {
    std::vector<std::size_t> idx;
    std::vector<const ErrorGrid*> seg;
    for (std::size_t k = 0; k < R->stations.size(); ++k)
      if (!R->stations[k].skipped && R->stations[k].segment_index == g &&
          !fitCasts(R->stations[k], config).empty()) {
        idx.push_back(k);
        seg.push_back(&grids[k]);
      }
    std::vector<double> a, b;
    runningMeanMinimum(seg, config.grid.running_mean, &a, &b);
    for (std::size_t m = 0; m < idx.size(); ++m) {
      R->stations[idx[m]].grid_a_deg = a[m];
      R->stations[idx[m]].grid_b_deg = b[m];
    }
  }
  R->timings_s["grid"] = since(t0);
}

/// A station as the joint fit sees it, started at the grid's solution.
JointStation jointStation(const StationResult& st, const CruiseConfig& config) {
  JointStation j;
  j.segment = st.segment_index;
  j.time_days = st.reduction.t_start / kSecondsPerDay;
  j.casts = fitCasts(st, config);
  j.headings = st.headings;
  const HeadingOscillation& osc = st.reduction.oscillation;
  const bool grid = std::isfinite(st.grid_a_deg);  // (no grid without SADCP)
  j.start_a_deg = grid ? st.grid_a_deg : osc.ok ? osc.a_deg : 0.0;
  j.start_b_deg = grid ? st.grid_b_deg : osc.ok ? osc.b_deg : 0.0;
  if (osc.ok) {
    j.has_oscillation = true;
    j.osc_a_deg = osc.a_deg;
    j.osc_b_deg = osc.b_deg;
    for (int i = 0; i < 3; ++i) j.osc_info[i] = osc.info[i];
  }
  return j;
}

/// The stations' normalised misfits at the joint sinusoid's solution, with
/// the direction of each one's flow past the package (cast_correlation.h:
/// the component the correlation is estimated in).
std::vector<CastMisfitSample> castMisfits(const CruiseResult& R, const std::vector<JointStation>& js) {
  std::vector<CastMisfitSample> samples;
  for (std::size_t m = 0; m < js.size(); ++m) {
    const JointStationFit& f = R.joint.station[m];
    if (!std::isfinite(f.a_deg) || !std::isfinite(f.b_deg) || js[m].casts.empty()) continue;
    CastMisfitSample s;
    Complex flow(0, 0);  // the flow past the package, as the casts weigh it
    for (const VirtualCast* c : js[m].casts) flow += c->totalWeight();
    if (std::abs(flow) > 0) s.direction = flow / std::abs(flow);
    for (const VirtualCast* c : js[m].casts) {
      const int w = static_cast<int>(c->window);
      s.misfit[w] = (c->evaluateSinusoid(f.a_deg, f.b_deg) - c->sadcp) / c->sadcp_sigma;
      s.present[w] = true;
    }
    samples.push_back(s);
  }
  return samples;
}

/// Stage 5a: the casts' correlation from the first joint sinusoid's misfits
/// (docs/design.md §3), and every fitted station's casts decorrelated by it
/// for the fits that follow (js[m] and the stations' headings rebuilt on
/// them).  False where the casts stay as they are (correlation: none, one
/// cast, too few stations: the last warned).
bool decorrelateFitCasts(CruiseResult* R, const std::vector<std::size_t>& idx,
                         std::vector<JointStation>* js) {
  const CruiseConfig& config = R->config;
  CastCorrelation& cc = R->cast_correlation;
  if (config.cast_correlation == CastCorrelationMode::kNone) {
    cc.note = "virtual_casts.correlation: none";
    return false;
  }
  cc = estimateCastCorrelation(castMisfits(*R, *js));
  if (cc.warn) R->warnings.push_back(cc.note);
  if (!cc.estimated) return false;
  for (std::size_t m = 0; m < idx.size(); ++m) {
    StationResult& st = R->stations[idx[m]];
    st.decorrelated_casts = decorrelateCasts((*js)[m].casts, cc);
    (*js)[m].casts = fitCasts(st, config);  // now the decorrelated ones
    st.headings = (*js)[m].headings = prepareStationHeadings((*js)[m].casts);
  }
  return true;
}

/// One head's choice in segment g: its stations' pooled second harmonic
/// (from their evidence `with_second`), and where it is present that
/// evidence put in the place of `used`; said in the run's evidence notes.
SecondHarmonicPool chooseForHead(CruiseResult* R, int g, const char* head,
                                 HeadingOscillation StationReduction::*used,
                                 HeadingOscillation StationReduction::*with_second) {
  std::vector<StationResult*> who;
  std::vector<const HeadingOscillation*> evidence;
  for (StationResult& st : R->stations)
    if (!st.skipped && st.segment_index == g) {
      who.push_back(&st);
      evidence.push_back(&(st.reduction.*with_second));
    }
  const SecondHarmonicPool P = poolSecondHarmonic(evidence);
  if (!P.present) return P;
  for (StationResult* st : who) st->reduction.*used = st->reduction.*with_second;
  char note[360];
  std::snprintf(note, sizeof note,
                "segment %s: a second harmonic of the %sheading error, (%.2f +- %.2f, %.2f +- "
                "%.2f) deg from %d stations' heading oscillation (chi2 %.1f): their evidence with "
                "it regressed",
                R->config.segmentName(g).c_str(), head, P.a2_deg, P.a2_sd_deg, P.b2_deg,
                P.b2_sd_deg, P.stations, P.chi2);
  R->evidence_notes.push_back(note);
  return P;
}

/// Stage 4b (reduction.oscillation_harmonics auto): per segment, its
/// stations' pooled second harmonic; where it is present the stations take
/// their heading-oscillation evidence with it regressed (docs/design.md §3).
/// Each compass chooses alone: the up head's own where the heads are fitted
/// separately.
void chooseOscillationHarmonics(CruiseResult* R) {
  const CruiseConfig& config = R->config;
  if (config.reduction.oscillation_harmonics != OscillationHarmonics::kAuto) return;
  const bool up_own = fitsHeadsSeparately(config);
  for (int g = 0; g < config.segmentCount(); ++g) {
    R->second_harmonic.push_back(chooseForHead(R, g, "", &StationReduction::oscillation,
                                               &StationReduction::oscillation_with_second));
    if (up_own)
      R->up_second_harmonic.push_back(
          chooseForHead(R, g, "up head's ", &StationReduction::second_oscillation,
                        &StationReduction::second_oscillation_with_second));
  }
}

/// Stage 5: the joint fits of the whole cruise, the sinusoid and the
/// constant offset; marks the stations that entered them (in_joint).
/// threads: for the stations' headings (0: one per core).
void fitJointModels(CruiseResult* R, int threads) {
  const CruiseConfig& config = R->config;
  std::vector<JointStation> js;
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < R->stations.size(); ++k) {
    StationResult& st = R->stations[k];
    if (st.skipped) continue;
    JointStation j = jointStation(st, config);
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
  // each station's headings prepared on the threads (independent)
  parallelFor(js.size(), threads, [&](std::size_t m) {
    R->stations[idx[m]].headings = js[m].headings = prepareStationHeadings(js[m].casts);
  });
  R->joint = fitJointSinusoid(js, config.joint);
  if (decorrelateFitCasts(R, idx, &js)) R->joint = fitJointSinusoid(js, config.joint);
  for (std::size_t m = 0; m < js.size(); ++m) {
    const double c0 = R->stations[idx[m]].constant.c_deg;
    js[m].start_a_deg = std::isfinite(c0) ? c0 : 0.0;
    js[m].start_b_deg = 0;
  }
  R->joint_constant = fitJointConstant(js, config.joint);
  for (std::size_t m = 0; m < idx.size(); ++m) {
    StationResult& st = R->stations[idx[m]];
    st.joint = R->joint.station[m];
    st.joint_constant = R->joint_constant.station[m];
    st.joint_note = R->joint.station[m].covariance_note;
  }
  if (!R->joint.converged) R->warnings.push_back("joint fit did not converge: " + R->joint.termination);
  if (fitsHeadsSeparately(config)) fitBothCompasses(R);  // docs/design.md §14
  describeEvidence(R);
  for (const JointSegmentStep& g : R->joint.segment_step)
    if (!g.not_identifiable.empty())
      R->warnings.push_back("segment " + config.segmentName(g.segment) + ": joint sinusoid " +
                            g.not_identifiable);
}

/// Stage 6a without SADCP (one head, docs/design.md §14): one field per
/// segment on the stations' heading-oscillation evidence alone, through the
/// field's exact first harmonic (the two-head physical fit with the down
/// head's evidence only), started as fitHardIronSegments does.  False when
/// no station has that evidence and H.
bool fitHardIronSegmentsOnOscillation(CruiseResult* R) {
  const CruiseConfig& config = R->config;
  const int nseg = config.segmentCount();
  std::vector<DualHeadHardIronStation> hs;
  std::vector<double> start_bf[2], start_br[2], cnt(nseg, 0);
  for (int h = 0; h < 2; ++h) start_bf[h] = start_br[h] = std::vector<double>(nseg, 0);
  for (const auto& st : R->stations) {
    if (!st.in_joint || !(st.H_nT > 0)) continue;
    const JointStation j = jointStation(st, config);
    if (!j.has_oscillation) continue;
    DualHeadHardIronStation d;
    d.segment = st.segment_index;
    d.H_nT = st.H_nT;
    d.oscillation[0].ok = true;
    d.oscillation[0].a_deg = j.osc_a_deg;
    d.oscillation[0].b_deg = j.osc_b_deg;
    for (int i = 0; i < 3; ++i) d.oscillation[0].info[i] = j.osc_info[i];
    hs.push_back(d);
    if (!std::isfinite(st.joint.a_deg) || !std::isfinite(st.joint.b_deg)) continue;
    start_bf[0][st.segment_index] += st.joint.b_deg * kDegToRad * st.H_nT;
    start_br[0][st.segment_index] += st.joint.a_deg * kDegToRad * st.H_nT;
    ++cnt[st.segment_index];
  }
  if (hs.empty()) {
    R->hard_iron_note = "no station has SADCP or the heading-oscillation evidence together with "
                        "the Earth's horizontal field H (give a magnetic model)";
    return false;
  }
  for (int g = 0; g < nseg; ++g)
    if (cnt[g] > 0) {
      start_bf[0][g] /= cnt[g];
      start_br[0][g] /= cnt[g];
    }
  R->hard_iron = fitDualHeadHardIron(hs, nseg, start_bf, start_br, config.hard_iron).head[0];
  R->hard_iron_note = "without SADCP: the field of each segment and station from the "
                      "heading-oscillation evidence alone";
  return true;
}

/// Stage 6a: one spurious field per segment against each station's H,
/// started at the joint sinusoid's first-order field (b = b_f/H, a = b_r/H,
/// radians); without SADCP at any station, on the heading-oscillation
/// evidence.  False when no station has H.
bool fitHardIronSegments(CruiseResult* R) {
  const CruiseConfig& config = R->config;
  const int nseg = config.segmentCount();
  std::vector<HardIronStation> hs;
  std::vector<double> sbf(nseg, 0), sbr(nseg, 0), cnt(nseg, 0);
  for (const auto& st : R->stations) {
    if (!st.in_joint || !(st.H_nT > 0) || fitCasts(st, config).empty()) continue;
    hs.push_back({st.segment_index, st.H_nT, fitCasts(st, config), st.headings});
    if (!std::isfinite(st.joint.a_deg) || !std::isfinite(st.joint.b_deg)) continue;  // not identifiable: no start from it
    sbf[st.segment_index] += st.joint.b_deg * kDegToRad * st.H_nT;
    sbr[st.segment_index] += st.joint.a_deg * kDegToRad * st.H_nT;
    ++cnt[st.segment_index];
  }
  if (hs.empty() && !fitHardIronSegmentsOnOscillation(R)) return false;
  for (int g = 0; g < nseg; ++g)
    if (cnt[g] > 0) {
      sbf[g] /= cnt[g];
      sbr[g] /= cnt[g];
    }
  if (!hs.empty()) R->hard_iron = fitHardIron(hs, nseg, sbf, sbr, config.hard_iron);
  R->hard_iron_done = true;
  for (int g = 0; g < nseg; ++g)
    if (R->hard_iron.segment[g].note.rfind("not identifiable", 0) == 0)
      R->warnings.push_back("segment " + config.segmentName(g) + ": hard-iron field " +
                            R->hard_iron.segment[g].note);
  for (int g = 0; g < nseg; ++g)  // each segment's field is a solve of its own
    if (R->hard_iron.segment[g].not_converged)
      R->warnings.push_back("segment " + config.segmentName(g) + ": hard-iron field " +
                            R->hard_iron.segment[g].note);
  return true;
}

/// Stage 6b: a field of its own per station, a random walk in nT started
/// at its segment's field.
void fitHardIronWalk(CruiseResult* R) {
  const CruiseConfig& config = R->config;
  std::vector<HardIronWalkStation> hs;
  std::vector<StationResult*> who;
  for (auto& st : R->stations) {
    // every station of the joint fit, as there: its SADCP, its
    // heading-oscillation evidence, or (neither) the walk between its
    // neighbours alone, with the walk's sigma
    if (!st.in_joint || !(st.H_nT > 0)) continue;
    const JointStation j = jointStation(st, config);
    HardIronWalkStation h;
    h.segment = st.segment_index;
    h.time_days = st.reduction.t_start / kSecondsPerDay;
    h.casts = fitCasts(st, config);
    h.headings = st.headings;
    h.H_nT = st.H_nT;
    h.has_oscillation = j.has_oscillation;
    h.osc_a_deg = j.osc_a_deg;
    h.osc_b_deg = j.osc_b_deg;
    for (int i = 0; i < 3; ++i) h.osc_info[i] = j.osc_info[i];
    hardIronWalkStart(*R, st, &h.start_bf_nT, &h.start_br_nT);
    hs.push_back(h);
    who.push_back(&st);
  }
  R->hard_iron_walk = fitHardIronWalk(hs, config.hard_iron_walk);
  for (std::size_t m = 0; m < who.size(); ++m) {
    StationResult& st = *who[m];
    const HardIronWalkStationFit& f = R->hard_iron_walk.station[m];
    st.hard_iron_walk = true;
    st.hard_iron_bf_nT = f.bf_nT;
    st.hard_iron_br_nT = f.br_nT;
    st.hard_iron_bf_sd_nT = f.bf_sd_nT;
    st.hard_iron_br_sd_nT = f.br_sd_nT;
    st.hard_iron_rho = f.rho;
    st.hard_iron_note = f.note;
    st.hard_iron_walk_end_bf_nT = f.end_bf_nT;
    st.hard_iron_walk_end_br_nT = f.end_br_nT;
  }
  // a walk not identifiable, said unless its segment's field said the same
  // (too few stations): its edge is its own
  for (const JointSegmentStep& g : R->hard_iron_walk.segment_step) {
    const bool segment_said = g.segment >= 0 &&
                              g.segment < static_cast<int>(R->hard_iron.segment.size()) &&
                              R->hard_iron.segment[g.segment].note == g.not_identifiable;
    if (!g.not_identifiable.empty() && !segment_said)
      R->warnings.push_back("segment " + config.segmentName(g.segment) + ": hard-iron walk's field " +
                            g.not_identifiable);
  }
  if (!R->hard_iron_walk.converged)
    R->warnings.push_back("hard-iron random-walk fit did not converge: " +
                          R->hard_iron_walk.termination);
}

/// Stages 5 and 6: the cruise-wide fits.
void fitCruiseModels(CruiseResult* R, const ProgressCallback& progress, int threads) {
  const auto t0 = Clock::now();
  chooseEvidence(R);  // LADCP-only evidence where SADCP is missing (docs/design.md §14)
  const CruiseConfig& config = R->config;
  if (config.joint_enabled) fitJointModels(R, threads);
  if (config.hard_iron_enabled && config.joint_enabled && fitsHeadsSeparately(config))
    fitBothHardIron(R);  // a field per head and segment (docs/design.md §14)
  else if (config.hard_iron_enabled && config.joint_enabled && fitHardIronSegments(R) &&
           config.hardIronWalkEnabled())
    fitHardIronWalk(R);
  R->timings_s["hard_iron"] = R->hard_iron.seconds + R->hard_iron_walk.seconds;
  // the deviation cards and the model choice (model_choice.h)
  chooseModels(config, R, progress);
  R->timings_s["model_choice"] = R->choice.seconds;  // of which the two cards on all stations:
  R->timings_s["deviation_card"] = R->choice.card.seconds;
  R->timings_s["five_term"] = R->choice.five_term.seconds;
  R->timings_s["joint"] = R->joint.seconds;  // the sinusoid fit
  R->timings_s["joint_constant"] = R->joint_constant.seconds;
  R->timings_s["joint_total"] = since(t0);
}

/// Stage 7: LADCP - SADCP of every model and virtual cast.
void computeMisfits(CruiseResult* R) {
  for (auto& st : R->stations) {
    for (auto& row : st.misfit) row.fill(Complex(kNaN, kNaN));
    if (st.skipped) continue;
    HeadingModel hi, up_hi;
    // (dual-head: both heads' fields, each turning its own head's ensembles)
    const bool has_hi = st.in_joint && stationHardIronModel(*R, st, &hi) &&
                        (!st.has_up_joint || stationUpHardIronModel(*R, st, &up_hi));
    for (int w = 0; w < 3; ++w) {
      if (!st.reduction.cast_ok[w]) continue;
      const VirtualCast& vc = st.reduction.cast[w];
      auto& m = st.misfit;
      m[int(FitModel::kOrig)][w] = vc.evaluateConstant(0.0) - vc.sadcp;
      m[int(FitModel::kConstant)][w] = vc.evaluateConstant(st.constant.c_deg) - vc.sadcp;
      m[int(FitModel::kGrid)][w] = vc.evaluateSinusoid(st.grid_a_deg, st.grid_b_deg) - vc.sadcp;
      // (dual-head: each head's contributions turned by its own model)
      if (st.in_joint)
        m[int(FitModel::kJoint)][w] =
            (st.has_up_joint ? vc.evaluateHeads(HeadingModel::sinusoid(st.joint.a_deg, st.joint.b_deg),
                                                HeadingModel::sinusoid(st.up_joint.a_deg,
                                                                       st.up_joint.b_deg))
                             : vc.evaluateSinusoid(st.joint.a_deg, st.joint.b_deg)) -
            vc.sadcp;
      if (has_hi)
        m[int(FitModel::kHardIron)][w] =
            (st.has_up_joint ? vc.evaluateHeads(hi, up_hi) : vc.evaluate(hi)) - vc.sadcp;
      if (st.best.ok)
        m[int(FitModel::kRecommended)][w] =
            (st.best.per_head ? vc.evaluateHeads(st.best.heading, st.best.up_heading)
                              : vc.evaluate(st.best.heading)) -
            vc.sadcp;
      if (st.has_truth)
        m[int(FitModel::kTruth)][w] =
            (st.has_up_joint && st.truth.has_up
                 ? vc.evaluateHeads(st.truth.model(), st.truth.upModel())
                 : vc.evaluate(st.truth.model())) -
            vc.sadcp;
    }
  }
}

/// The absolute profile U_0 + (down + up)/2 at nodes k dz (NaN outside).
std::vector<Complex> absoluteProfile(const ShearProfile& prof, Complex U0) {
  const int last = std::max(prof.last_node[0], prof.last_node[1]);
  const int first = std::min(prof.first_node[0], prof.first_node[1]);
  std::vector<Complex> out(std::max(0, last + 1), Complex(kNaN, kNaN));
  for (int k = first; k <= last; ++k) {
    const double z = k * prof.dz;
    out[k] = U0 + 0.5 * (prof.at(0, z) + prof.at(1, z));
  }
  return out;
}

/// The upper median of v (v not empty; reordered).
double upperMedian(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// A cruise whose stations' package offsets (the LADCP's estimate at the
/// recommended correction) put the windows' own barotropic reference off by
/// more than kPackageOffsetWarnMs at the median station, where that
/// reference is in use: a warning that says so and names
/// virtual_casts.barotropic: cast (docs/design.md §3).  The median, since
/// one station's estimate carries its profile's error (tens of metres on
/// the deepest simulated casts).
void warnPackageOffset(CruiseResult* R) {
  constexpr double kPackageOffsetWarnMs = 0.04;
  if (R->config.reduction.barotropic != BarotropicReference::kWindow) return;
  std::vector<double> bias, offset;
  for (const StationResult& st : R->stations) {
    if (!st.has_package_offset) continue;
    bias.push_back(st.package_offset.windowBiasMs());
    offset.push_back(std::max(std::abs(st.package_offset.down_end_m),
                              std::abs(st.package_offset.up_start_m)));
  }
  if (bias.empty()) return;
  const double median_bias = upperMedian(bias), median_offset = upperMedian(offset);
  if (!(median_bias > kPackageOffsetWarnMs)) return;
  char text[800];
  std::snprintf(text, sizeof text,
                "the package trails the ship: at the median of %zu station(s) by %.0f m at the "
                "down window's end or the up window's start (stations.csv package_offset_down_m, "
                "package_offset_up_m; the LADCP's estimate at the recommended correction, which "
                "takes the depth-mean flow as steady over the cast: a tide that turns reads as "
                "an offset too), which puts the windows' own barotropic reference off by %.1f "
                "cm/s along the ship's drift, of opposite sign in the down and up casts; "
                "virtual_casts.barotropic: cast avoids it where the flow was steady",
                bias.size(), median_offset, 100 * median_bias);
  R->warnings.push_back(text);
}

/// One station's corrected profiles: uncorrected, joint, hard-iron.
void stationProfiles(const CruiseResult& R, const StationInput& in, const Navigation& nav,
                     StationResult* st) {
  const ReductionSettings& rs = R.config.reduction;
  const CastPlan plan = planCast(in.cast, in.has_own_navigation ? in.navigation : nav, rs);
  HeadingModel hi, up_hi;
  const bool has_hi = stationHardIronModel(R, *st, &hi) &&
                      (!st->has_up_joint || stationUpHardIronModel(R, *st, &up_hi));
  for (int which = 0; which < 4; ++which) {
    if (which == 2 && !has_hi) continue;
    if (which == 3 && !st->best.ok) continue;
    const HeadingModel m = which == 0   ? HeadingModel::none()
                           : which == 1 ? HeadingModel::sinusoid(st->joint.a_deg, st->joint.b_deg)
                           : which == 2 ? hi
                                        : st->best.heading;
    ShearProfile prof;
    Complex U0;
    const HeadingModel up_m = HeadingModel::sinusoid(st->up_joint.a_deg, st->up_joint.b_deg);
    // the windows' own references (the profiles do not depend on them), for
    // the package's offset at the recommended correction
    ReductionSettings window_rs = rs;
    window_rs.barotropic = BarotropicReference::kWindow;
    std::array<Complex, 3> refs;
    processCast(in.cast, st->declination_deg, m, plan, window_rs, &prof, &U0,
                in.has_second ? &in.second : nullptr,
                !st->has_up_joint ? nullptr
                : which == 1      ? &up_m
                : which == 2      ? &up_hi
                : st->best.per_head ? &st->best.up_heading
                                    : nullptr,
                &refs);
    if (which == 3) {
      st->package_offset = packageOffset(plan, refs);
      st->has_package_offset = true;
    }
    std::vector<Complex>& out = which == 0   ? st->profile_orig
                                : which == 1 ? st->profile_joint
                                : which == 2 ? st->profile_hard_iron
                                             : st->profile_recommended;
    out = absoluteProfile(prof, U0);
    st->profile_dz = prof.dz;
  }
}

/// Stage 8: corrected upper-ocean profiles of the joint fit's stations,
/// from the inputs kept at loading (nothing is read again).
void computeProfiles(CruiseResult* R, const std::vector<StationInput>& inputs,
                     const Navigation& nav, int threads) {
  const auto t0 = Clock::now();
  if (R->config.joint_enabled) {
    parallelFor(R->stations.size(), threads, [&](std::size_t k) {
      StationResult& st = R->stations[k];
      if (!st.in_joint) return;
      try {
        stationProfiles(*R, inputs[k], nav, &st);
      } catch (const std::exception& e) {
        st.joint_note += std::string(" profile not computed: ") + e.what();
      }
    });
  }
  warnPackageOffset(R);
  R->timings_s["profiles"] = since(t0);
}

}  // namespace

JointStation stationJointStation(const StationResult& s, const CruiseConfig& c) {
  return jointStation(s, c);
}

namespace {

/// Cast start of a station that enters the fits (s since 1970); +inf for
/// one that does not (skipped), which no fit chains.
double castStart(const StationResult& st) {
  const double t = st.reduction.t_start;
  return !st.skipped && std::isfinite(t) ? t : INFINITY;
}

/// A cruise whose station numbers do not follow the casts is said: how
/// many stations were cast before a lower-numbered one, and the first.
void warnOutOfCastOrder(CruiseResult& R) {
  int earlier = 0;
  const StationResult *latest = nullptr, *first = nullptr, *after = nullptr;
  for (const StationResult& s : R.stations) {
    if (!std::isfinite(castStart(s))) continue;
    if (!latest || castStart(s) >= castStart(*latest)) {
      latest = &s;
    } else if (earlier++ == 0) {
      first = &s;
      after = latest;
    }
  }
  if (earlier == 0) return;
  R.warnings.push_back(std::to_string(earlier) +
                       " station(s) cast before a lower-numbered one (first: station " +
                       std::to_string(first->number) + " at " + isoTime(castStart(*first)) +
                       ", after station " + std::to_string(after->number) + " at " +
                       isoTime(castStart(*after)) +
                       "): the fits chain the stations of each compass segment in the order of "
                       "their casts");
}

/// Two stations whose casts start at the same second are most likely one
/// cast given twice (a file copied under another number): both are fitted,
/// weighing that cast twice, so it is said.  `order`: the stations by cast
/// start.
void warnSameCastStart(CruiseResult* R, const std::vector<std::size_t>& order) {
  const std::vector<StationResult>& st = R->stations;
  int pairs = 0;
  std::string first;
  for (std::size_t k = 1; k < order.size(); ++k) {
    const StationResult &a = st[order[k - 1]], &b = st[order[k]];
    if (!std::isfinite(castStart(b)) || std::fabs(castStart(b) - castStart(a)) >= 1.0) continue;
    if (pairs++ == 0)
      first = "stations " + std::to_string(a.number) + " and " + std::to_string(b.number) +
              " at " + isoTime(castStart(a));
  }
  if (pairs > 0)
    R->warnings.push_back(std::to_string(pairs) +
                          " pair(s) of stations whose casts start at the same second (first: " +
                          first + "): the same cast given twice? Both are fitted, that cast "
                          "weighing twice");
}

/// Two stations whose casts overlap in time (one cast cut into two, a file
/// under another station's number) share ensembles, which weigh twice; the
/// run names the pairs (up to five; those starting at the same second are
/// warnSameCastStart's).  `order`: the stations by cast start.
void warnOverlappingCasts(CruiseResult* R, const std::vector<std::size_t>& order) {
  const std::vector<StationResult>& st = R->stations;
  int pairs = 0;
  std::string named;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const StationResult& a = st[order[k]];
    if (!std::isfinite(castStart(a))) break;  // the skipped ones come last
    for (std::size_t j = k + 1; j < order.size(); ++j) {
      const StationResult& b = st[order[j]];
      if (!(castStart(b) < a.reduction.t_end)) break;
      if (std::fabs(castStart(b) - castStart(a)) < 1.0) continue;
      if (pairs++ < 5)
        named += std::string(named.empty() ? "" : "; ") + std::to_string(a.number) + " and " +
                 std::to_string(b.number) + " (" + isoTime(castStart(b)) + " to " +
                 isoTime(std::min(a.reduction.t_end, b.reduction.t_end)) + ")";
    }
  }
  if (pairs > 0)
    R->warnings.push_back(std::to_string(pairs) + " pair(s) of stations whose casts overlap in time: " +
                          named + (pairs > 5 ? "; ..." : "") +
                          ": one cast cut into two, or a file under another station's number? "
                          "Both are fitted, the shared time weighing twice");
}

/// The stations (and their kept inputs) in the order of their cast start,
/// as the random walks, the drifts and the grid's running mean chain them
/// (docs/design.md §4); a cruise whose station numbers do not follow the
/// casts is said in a warning.  Returns each station's place in station
/// order, for putInStationOrder.
std::vector<std::size_t> putInTimeOrder(CruiseResult* R, std::vector<StationInput>* inputs) {
  std::vector<StationResult>& st = R->stations;
  std::vector<std::size_t> order(st.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
    return castStart(st[i]) < castStart(st[j]);
  });
  warnOutOfCastOrder(*R);
  warnSameCastStart(R, order);
  warnOverlappingCasts(R, order);
  std::vector<StationResult> by_time;
  std::vector<StationInput> inputs_by_time;
  for (std::size_t k : order) {
    by_time.push_back(std::move(st[k]));
    inputs_by_time.push_back(std::move((*inputs)[k]));  // one per station (loadAndReduce)
  }
  st = std::move(by_time);
  *inputs = std::move(inputs_by_time);
  return order;
}

/// Back to station order (the outputs' rows): station k of the time order
/// goes to place order[k].
void putInStationOrder(CruiseResult* R, const std::vector<std::size_t>& order) {
  std::vector<StationResult> by_number(R->stations.size());
  for (std::size_t k = 0; k < order.size(); ++k) by_number[order[k]] = std::move(R->stations[k]);
  R->stations = std::move(by_number);
}

}  // namespace

CruiseResult runCruise(const CruiseConfig& config, const RunOptions& options) {
  CruiseResult R;
  R.config = config;
  R.warnings = config.notes;
  Navigation navigation;
  std::vector<TruthRow> simulated_truth;
  std::vector<StationInput> inputs = loadAndReduce(&R, options, &navigation, &simulated_truth);
  attachTruth(&R, options, simulated_truth);
  const std::vector<std::size_t> station_order = putInTimeOrder(&R, &inputs);
  fitConstantOffsets(&R);
  fitGrid(&R, options);
  chooseOscillationHarmonics(&R);
  fitCruiseModels(&R, options.progress, options.threads);
  computeMisfits(&R);
  if (options.profiles) computeProfiles(&R, inputs, navigation, options.threads);
  putInStationOrder(&R, station_order);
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
  R->joint_coverage95 = R->hard_iron_coverage95 = R->recommended_coverage95 = kNaN;
  R->joint_coverage_stations = R->hard_iron_coverage_stations = 0;
  R->recommended_coverage_stations = 0;
  if (R->has_truth && R->config.joint_enabled) {
    int n = 0, in = 0, nh = 0, inh = 0, nr = 0, inr = 0;
    for (const auto& st : R->stations) {
      if (!st.in_joint || !st.has_truth) continue;
      if (st.best.ok && std::isfinite(st.best.sa_deg) && std::isfinite(st.best.sb_deg)) {
        ++nr;
        inr += inside95(st.truth.a_deg - st.best.a_deg, st.truth.b_deg - st.best.b_deg,
                        st.best.sa_deg, st.best.sb_deg, st.best.rho);
      }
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
    if (nr) R->recommended_coverage95 = static_cast<double>(inr) / nr;
    R->joint_coverage_stations = n;
    R->hard_iron_coverage_stations = nh;
    R->recommended_coverage_stations = nr;
  }
  R->ab_errors.clear();
  const CruiseConfig& c = R->config;
  for (int sgi = 0; sgi < c.segmentCount(); ++sgi) {
    for (int w : {2, 0, 1}) {
      for (int m = 0; m < static_cast<int>(FitModel::kCount); ++m) {
        if (m == int(FitModel::kTruth) && !R->has_truth) continue;
        if (m == int(FitModel::kJoint) && !c.joint_enabled) continue;
        if (m == int(FitModel::kHardIron) && !R->hasHardIron()) continue;
        if (m == int(FitModel::kRecommended) && !R->choice.done) continue;
        Table1Row row;
        row.segment = c.segmentName(sgi);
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
      // (and the recommended model's, est 3)
      for (int est = 0; est < 4; ++est) {
        if (est == 1 && !c.joint_enabled) continue;
        if (est == 2 && !R->hasHardIron()) continue;
        if (est == 3 && !R->choice.done) continue;
        AbError e;
        e.segment = c.segmentName(sgi);
        e.estimator = est == 0 ? "grid" : est == 1 ? "joint" : est == 2 ? "hard_iron" : "recommended";
        double s = 0;
        for (const auto& st : R->stations) {
          if (st.skipped || st.segment_index != sgi || !st.has_truth) continue;
          if (est >= 1 && !st.in_joint) continue;
          double a = est == 0 ? st.grid_a_deg : st.joint.a_deg;
          double b = est == 0 ? st.grid_b_deg : st.joint.b_deg;
          if (!std::isfinite(a)) continue;  // no grid without SADCP
          if (est == 2) {
            HeadingModel m;
            if (!stationHardIronModel(*R, st, &m)) continue;
            firstHarmonic(m, &a, &b);
          }
          if (est == 3) {
            if (!st.best.ok) continue;
            a = st.best.a_deg;
            b = st.best.b_deg;
          }
          ++e.n;
          s += std::pow(a - st.truth.a_deg, 2) + std::pow(b - st.truth.b_deg, 2);
        }
        e.rms_deg = e.n ? std::sqrt(s / e.n) : kNaN;
        R->ab_errors.push_back(e);
      }
      addUpHeadErrors(R, sgi, c.segmentName(sgi));  // dual-head (docs/design.md §14)
    }
  }
}

}  // namespace compasscal
