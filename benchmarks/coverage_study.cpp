// The coverage study (issue 8, item 6): for each scenario (cruise size) and
// model, over seeds no test uses, how often the truth lies inside the 95%
// ellipse, pooled over all stations and on the worst cruise, and the (a, b)
// RMS error against the truth as a ratio to the grid's.  Models: the joint
// sinusoid ((a, b) against the truth's first harmonic) and the hard-iron walk
// (its field (b_f, b_r) against the simulated spurious field; its first
// harmonic for the error ratio).  Runs with the defaults of the library
// (model.joint / model.hard_iron) unless told otherwise.  Per scenario it
// also prints how many cruises calibrated 95% ellipses would put below 0.85
// (their stations missing independently, or whole segments at once, or as
// a Markov chain whose misses run together as each model's observed misses
// do), to set against the observed count.
//   build/coverage_study [configs folder] [scenario names...] [seeds...]
//                        [--oscillation on|off] [--turn DEG_PER_HOUR] [--misses]
//                        [--drift DEG_PER_DAY NT_PER_DAY] [--by-segment]
//                        [--oscillation-sigma-factors F1,F2,...] [--step day|station]
//                        [--oscillation-harmonics first|second|auto]
// (--misses: list every station whose truth is outside the joint sinusoid's
// or the recommended model's ellipse, with its Mahalanobis d^2)
// (--turn: the sd of the rate at which the flow past the package turns
// during a cast, the scenario's drift.turn_deg_per_hour)
// (--by-segment: per segment and model, the pooled coverage and the median
// Mahalanobis d^2 over the median of chi^2_2 (1.386): the factor by which the
// ellipses' variances are too small (> 1) or too large (< 1).)
// (--drift: the walks' drift priors, model.joint.drift_deg_per_day and
// model.hard_iron.drift_nT_per_day, instead of the defaults)
// (--oscillation-sigma-factors: model.joint.oscillation_sigma_factors, the
// candidate factors on the oscillation evidence's sigmas, e.g. 1 for the
// stated sigmas; default the library's 0.354,0.5,0.707,1,1.41,2)
// (--step: the walks' time step, model.joint.step: a step per sqrt(day), the
// default, or per station)
// (--cast-correlation: virtual_casts.correlation; --field-walk: every
// simulated compass's spurious_field_nT.walk_nT_per_sqrt_day; --walk-candidates:
// the hard-iron walk's ladder, model.hard_iron.walk_candidates_nT)
// (--oscillation-harmonics: reduction.oscillation_harmonics)
// (default scenarios sim_kn9710_18, sim_kn9710_40, sim_kn9710,
// sim_kn9710_200; default seeds 1001..1010; an argument of digits only is a
// seed)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "compasscal/app/cruise_run.h"
#include "compasscal/simulate/scenario.h"
#include "simulated_cruise.h"

using namespace compasscal;

namespace {

/// Coverage of one model pooled over cruises, and its worst cruise.
struct CoveragePool {
  double inside = 0, stations = 0, worst = INFINITY;
  unsigned worst_seed = 0;
  int cruises_without = 0;  ///< cruises where the model gave no ellipse
  int cruises_below = 0;    ///< cruises below the target of every cruise (0.85)
  void add(double coverage, int n, unsigned seed) {
    if (n <= 0 || !std::isfinite(coverage)) {
      ++cruises_without;
      return;
    }
    cruises_below += coverage < 0.85;
    inside += coverage * n;
    stations += n;
    if (coverage < worst) {
      worst = coverage;
      worst_seed = seed;
    }
  }
  double pooled() const { return stations > 0 ? inside / stations : NAN; }
};

/// The chance that a cruise falls below 0.85 although its 95% ellipses are
/// calibrated (each station's truth outside with probability 0.05), for
/// the cruise's segment sizes: with the stations' misses independent
/// (binomial), and with each segment missing as a whole (a stiff walk:
/// one error shared by its stations).
struct CalibratedBelow {
  double independent = 0, by_segment = 0;
};

CalibratedBelow calibratedBelow(const std::vector<int>& segment_sizes) {
  int n = 0;
  for (int m : segment_sizes) n += m;
  CalibratedBelow c;
  if (n <= 0) return c;
  const double p = 0.05;
  double inside = 0;  // P(misses <= 0.15 n)
  double term = std::pow(1 - p, n);  // P(k = 0)
  for (int k = 0; k <= n && k <= 0.15 * n + 1e-9; ++k) {
    inside += term;
    term *= (n - k) / (k + 1.0) * p / (1 - p);
  }
  c.independent = 1 - inside;
  const std::size_t S = segment_sizes.size();
  for (unsigned mask = 0; mask < (1u << S); ++mask) {
    int missed = 0, count = 0;
    for (std::size_t g = 0; g < S; ++g)
      if (mask & (1u << g)) {
        missed += segment_sizes[g];
        ++count;
      }
    if (missed > 0.15 * n + 1e-9)
      c.by_segment += std::pow(p, count) * std::pow(1 - p, static_cast<double>(S - count));
  }
  return c;
}

/// How much a model's misses persist from station to station: over the
/// pairs of consecutive stations of a segment (in cast order) whose first
/// missed, the fraction whose second missed too.  Independent misses of
/// calibrated ellipses give 0.05; a stiff walk's, near 1.
struct MissPersistence {
  double after_miss = 0, both = 0;
  void add(const std::vector<double>& d2) {  // one segment's, in cast order
    for (std::size_t k = 0; k + 1 < d2.size(); ++k) {
      if (!(d2[k] > 5.991)) continue;
      ++after_miss;
      both += d2[k + 1] > 5.991;
    }
  }
  double persistence() const { return after_miss > 0 ? both / after_miss : NAN; }
};

/// The chance that a cruise falls below 0.85 although its 95% ellipses are
/// calibrated, when each segment's misses form a two-state Markov chain with
/// P(miss) = 0.05 and P(miss after a miss) = persistence (the misses
/// running together as the observed ones do; between the independent and
/// the whole-segment cases above, and above both where runs of a few tens
/// of stations miss).  Exact, by the distribution of the count of misses.
double calibratedBelowPersistent(const std::vector<int>& segment_sizes, double persistence) {
  const double p = 0.05;
  if (!(persistence >= 0 && persistence <= 1)) return NAN;
  const double enter = p * (1 - persistence) / (1 - p);  // P(miss after a hit)
  std::vector<double> total{1.0};  // P(k misses) over the segments so far
  int n = 0;
  for (int m : segment_sizes) {
    if (m <= 0) continue;
    n += m;
    // f[s][k]: k misses so far, the last station missed (s = 1) or not
    std::vector<double> hit(m + 1, 0.0), miss(m + 1, 0.0);
    hit[0] = 1 - p;
    miss[1] = p;
    for (int j = 1; j < m; ++j) {
      std::vector<double> h(m + 1, 0.0), x(m + 1, 0.0);
      for (int k = 0; k <= j; ++k) {
        h[k] += hit[k] * (1 - enter) + miss[k] * (1 - persistence);
        if (k + 1 <= m) x[k + 1] += hit[k] * enter + miss[k] * persistence;
      }
      hit.swap(h);
      miss.swap(x);
    }
    std::vector<double> next(total.size() + m, 0.0);
    for (std::size_t a = 0; a < total.size(); ++a)
      for (int k = 0; k <= m; ++k) next[a + k] += total[a] * (hit[k] + miss[k]);
    total.swap(next);
  }
  double below = 0;
  for (std::size_t k = 0; k < total.size(); ++k)
    if (k > 0.15 * n + 1e-9) below += total[k];
  return below;
}

/// The segment sizes of a cruise's stations in the joint fit (with a truth).
std::vector<int> segmentSizes(const CruiseResult& R) {
  std::map<std::string, int> size;
  for (const auto& st : R.stations)
    if (st.in_joint && st.has_truth) ++size[st.segment];
  std::vector<int> out;
  for (const auto& [name, m] : size) out.push_back(m);
  return out;
}

/// Station-weighted mean squares of the (a, b) errors per segment.
struct ErrorPool {
  double n = 0, grid2 = 0, joint2 = 0, hi2 = 0;
};

/// Mahalanobis d^2 of (dx, dy) under sigmas (sx, sy) and correlation rho.
double mahalanobis2(double dx, double dy, double sx, double sy, double rho) {
  const double sxx = sx * sx, syy = sy * sy, sxy = rho * sx * sy;
  return (syy * dx * dx - 2 * sxy * dx * dy + sxx * dy * dy) / (sxx * syy - sxy * sxy);
}

/// A station's Mahalanobis d^2 of its truth under the joint, the
/// recommended and the hard-iron walk's ellipses (NaN where it has none).
struct StationD2 {
  double joint = NAN, best = NAN, hard_iron = NAN;
};

StationD2 stationD2(const StationResult& st) {
  const auto& t = st.truth;
  StationD2 d;
  d.joint = mahalanobis2(t.a_deg - st.joint.a_deg, t.b_deg - st.joint.b_deg, st.joint.sa_deg,
                         st.joint.sb_deg, st.joint.rho);
  if (st.best.ok)
    d.best = mahalanobis2(t.a_deg - st.best.a_deg, t.b_deg - st.best.b_deg, st.best.sa_deg,
                          st.best.sb_deg, st.best.rho);
  if (st.hard_iron_walk && t.from_field)
    d.hard_iron = mahalanobis2(t.bf_nT - st.hard_iron_bf_nT, t.br_nT - st.hard_iron_br_nT,
                               st.hard_iron_bf_sd_nT, st.hard_iron_br_sd_nT, st.hard_iron_rho);
  return d;
}

/// Per segment and model, every station's Mahalanobis d^2 of its truth.
struct SegmentD2 {
  std::vector<double> joint, best, hard_iron;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double insideFraction(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  return static_cast<double>(std::count_if(v.begin(), v.end(), [](double d) { return d <= 5.991; })) /
         v.size();
}

/// Adds each station's d^2 of its truth under the joint, recommended and
/// hard-iron walk ellipses to its segment's lists (finite values only).
void collectD2(const CruiseResult& R, std::map<std::string, SegmentD2>* by_segment) {
  for (const auto& st : R.stations) {
    if (!st.in_joint || !st.has_truth) continue;
    SegmentD2& S = (*by_segment)[st.segment];
    const StationD2 d = stationD2(st);
    if (std::isfinite(d.joint)) S.joint.push_back(d.joint);
    if (std::isfinite(d.best)) S.best.push_back(d.best);
    if (std::isfinite(d.hard_iron)) S.hard_iron.push_back(d.hard_iron);
  }
}

void printD2(const std::string& name, const std::map<std::string, SegmentD2>& by_segment) {
  const double chi2_median = 1.3863;  // median of chi^2 with 2 degrees of freedom
  for (const auto& [segment, S] : by_segment)
    std::printf("  %-16s %-12s n %4zu | joint %5.3f d2/med %5.2f | rec %5.3f d2/med %5.2f | "
                "hi %5.3f d2/med %5.2f\n",
                name.c_str(), segment.c_str(), S.joint.size(), insideFraction(S.joint),
                median(S.joint) / chi2_median, insideFraction(S.best),
                median(S.best) / chi2_median, insideFraction(S.hard_iron),
                median(S.hard_iron) / chi2_median);
}

/// One line per station outside the joint or the recommended 95% ellipse.
void printMisses(const std::string& name, unsigned seed, const CruiseResult& R) {
  for (const auto& st : R.stations) {
    if (!st.in_joint || !st.has_truth) continue;
    const auto& t = st.truth;
    const StationD2 d = stationD2(st);
    const double dj = d.joint, dr = d.best, dh = d.hard_iron;
    if (!(dj > 5.991) && !(dr > 5.991) && !(dh > 5.991)) continue;
    std::printf("  miss %s %u %-12s st %3d %-4s truth (%6.1f, %6.1f) joint (%6.1f, %6.1f) "
                "sd (%4.1f, %4.1f) d2 %6.1f | %-10s (%6.1f, %6.1f) sd (%4.1f, %4.1f) d2 %6.1f "
                "| hi d2 %6.1f k %.2f | %s\n",
                name.c_str(), seed, st.segment.c_str(), st.number, t.package.c_str(), t.a_deg,
                t.b_deg, st.joint.a_deg, st.joint.b_deg, st.joint.sa_deg, st.joint.sb_deg, dj,
                st.best.model.c_str(), st.best.a_deg, st.best.b_deg, st.best.sa_deg,
                st.best.sb_deg, dr, dh, std::hypot(t.bf_nT, t.br_nT) / t.H_nT,
                st.evidence.c_str());
  }
}

/// The study's command line (defaults: the library's settings).
struct StudyOptions {
  std::string folder = "configs";
  std::vector<unsigned> seeds;
  std::vector<std::string> names;
  int oscillation = -1;           // -1: the default
  double turn_deg_per_hour = -1;  // -1: the scenario's
  int barotropic = -1;            // BarotropicReference; -1: the default
  double package_lag_m = -1;      // -1: the scenario's
  bool misses = false, by_segment = false;
  double drift_deg_per_day = -1, drift_nT_per_day = -1;  // -1: the defaults
  std::vector<double> sigma_factors;  // empty: the default
  int step = -1;                      // -1: the default; 0 day, 1 station
  int cast_correlation = -1;          // -1: the default; 0 estimate, 1 none
  int harmonics = -1;                 // reduction.oscillation_harmonics (-1: the default)
  double walk_nT = -1;                // -1: the scenario's field walk
  std::vector<double> walk_candidates;  // empty: the default ladder
};

std::vector<double> commaList(std::string t) {
  std::vector<double> out;
  while (!t.empty()) {
    const std::size_t comma = t.find(',');
    out.push_back(std::stod(t.substr(0, comma)));
    t = comma == std::string::npos ? "" : t.substr(comma + 1);
  }
  return out;
}

/// An option naming a value of enum E: its index into *out, or false
/// (printed) for a name E does not have.
template <typename E>
bool enumArgument(const std::string& flag, const char* text, int* out) {
  E m;
  if (!parseEnum(text, &m)) {
    std::fprintf(stderr, "coverage_study: %s: give %s\n", flag.c_str(), enumChoices<E>().c_str());
    return false;
  }
  *out = static_cast<int>(m);
  return true;
}

/// False (with the message printed) on a value it refuses.
bool parseOptions(int argc, char** argv, StudyOptions* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--misses") {
      o->misses = true;
    } else if (a == "--by-segment") {
      o->by_segment = true;
    } else if (a == "--oscillation" && i + 1 < argc) {
      o->oscillation = std::strcmp(argv[++i], "on") == 0;
    } else if (a == "--drift" && i + 2 < argc) {
      o->drift_deg_per_day = std::stod(argv[++i]);
      o->drift_nT_per_day = std::stod(argv[++i]);
    } else if (a == "--oscillation-sigma-factors" && i + 1 < argc) {
      o->sigma_factors = commaList(argv[++i]);
    } else if (a == "--cast-correlation" && i + 1 < argc) {
      if (!enumArgument<CastCorrelationMode>(a, argv[++i], &o->cast_correlation)) return false;
    } else if (a == "--oscillation-harmonics" && i + 1 < argc) {
      if (!enumArgument<OscillationHarmonics>(a, argv[++i], &o->harmonics)) return false;
    } else if (a == "--field-walk" && i + 1 < argc) {
      o->walk_nT = std::stod(argv[++i]);
    } else if (a == "--walk-candidates" && i + 1 < argc) {
      o->walk_candidates = commaList(argv[++i]);
    } else if (a == "--step" && i + 1 < argc) {
      const std::string v = argv[++i];
      if (v != "day" && v != "station") {
        std::fprintf(stderr, "coverage_study: --step %s: give day or station\n", v.c_str());
        return false;
      }
      o->step = v == "station";
    } else if (a == "--barotropic" && i + 1 < argc) {
      if (!enumArgument<BarotropicReference>(a, argv[++i], &o->barotropic)) return false;
    } else if (a == "--package-lag" && i + 1 < argc) {
      o->package_lag_m = std::stod(argv[++i]);
    } else if (a == "--turn" && i + 1 < argc) {
      o->turn_deg_per_hour = std::stod(argv[++i]);
    } else if (i == 1) {
      o->folder = a;
    } else if (compasscal_bench::isSeed(a)) {
      o->seeds.push_back(static_cast<unsigned>(std::stoul(a)));
    } else {
      o->names.push_back(a);
    }
  }
  if (o->seeds.empty())
    for (unsigned s = 1001; s <= 1010; ++s) o->seeds.push_back(s);
  if (o->names.empty()) o->names = {"sim_kn9710_18", "sim_kn9710_40", "sim_kn9710", "sim_kn9710_200"};
  return true;
}

/// The cruise of scenario sc at a seed, with the study's settings.
CruiseConfig studyCruise(const Scenario& sc, unsigned seed, const StudyOptions& o) {
  CruiseConfig c = compasscal_bench::simulatedCruise(sc, seed);
  if (o.oscillation >= 0)
    c.joint.heading_oscillation = c.hard_iron_walk.heading_oscillation = o.oscillation == 1;
  if (o.turn_deg_per_hour >= 0) c.scenario.drift_turn_deg_per_hour = o.turn_deg_per_hour;
  if (o.barotropic >= 0) c.reduction.barotropic = static_cast<BarotropicReference>(o.barotropic);
  if (o.package_lag_m >= 0) c.scenario.package_lag_m = o.package_lag_m;
  if (o.drift_deg_per_day >= 0) c.joint.drift_prior = o.drift_deg_per_day;
  if (o.drift_nT_per_day >= 0) c.hard_iron_walk.drift_nT_per_day = o.drift_nT_per_day;
  if (o.step >= 0)
    c.joint.step = c.hard_iron_walk.step = o.step == 1 ? WalkStep::kStation : WalkStep::kDay;
  if (o.cast_correlation >= 0) c.cast_correlation = static_cast<CastCorrelationMode>(o.cast_correlation);
  if (o.harmonics >= 0) c.reduction.oscillation_harmonics = static_cast<OscillationHarmonics>(o.harmonics);
  if (o.walk_nT >= 0)
    for (auto& comp : c.scenario.compasses) comp.field_walk_nT_per_sqrt_day = o.walk_nT;
  if (!o.walk_candidates.empty()) c.hard_iron_walk.walk_candidates_nT = o.walk_candidates;
  if (!o.sigma_factors.empty())
    c.joint.oscillation_sigma_factors = c.hard_iron_walk.oscillation_sigma_factors = o.sigma_factors;
  return c;
}

/// One scenario's cruises, pooled.
struct ScenarioPool {
  CoveragePool joint, hard_iron, recommended;
  std::map<std::string, ErrorPool> errors;
  std::map<std::string, SegmentD2> d2_by_segment;
  std::vector<std::string> order;
  double lowest_speedup = INFINITY;
  CalibratedBelow expected;  // summed over the cruises
  MissPersistence persist_joint, persist_hi, persist_rec;
  std::vector<std::vector<int>> cruise_segments;  // each cruise's segment sizes
  int not_converged = 0;
  int second_segments = 0, second_taken = 0;  // oscillation_harmonics auto

  void add(const CruiseResult& R, unsigned seed, bool by_segment) {
    not_converged += !R.joint.converged;
    for (const SecondHarmonicPool& P : R.second_harmonic) {
      ++second_segments;
      second_taken += P.present;
    }
    joint.add(R.joint_coverage95, R.joint_coverage_stations, seed);
    hard_iron.add(R.hard_iron_coverage95, R.hard_iron_coverage_stations, seed);
    recommended.add(R.recommended_coverage95, R.recommended_coverage_stations, seed);
    std::map<std::string, SegmentD2> d2;  // this cruise's, per segment in cast order
    collectD2(R, &d2);
    addPersistence(d2);
    if (by_segment)
      for (const auto& [segment, S] : d2) {
        SegmentD2& all = d2_by_segment[segment];
        all.joint.insert(all.joint.end(), S.joint.begin(), S.joint.end());
        all.best.insert(all.best.end(), S.best.begin(), S.best.end());
        all.hard_iron.insert(all.hard_iron.end(), S.hard_iron.begin(), S.hard_iron.end());
      }
    const CalibratedBelow cb = calibratedBelow(segmentSizes(R));
    expected.independent += cb.independent;
    expected.by_segment += cb.by_segment;
    cruise_segments.push_back(segmentSizes(R));
    lowest_speedup = std::min(lowest_speedup, R.timings_s.at("grid") / R.timings_s.at("joint"));
    for (const auto& e : R.ab_errors) addError(e);
  }

  /// Each model's misses in each segment of a cruise, in cast order (the
  /// stations' order in the result).
  void addPersistence(const std::map<std::string, SegmentD2>& d2) {
    for (const auto& [segment, S] : d2) {
      persist_joint.add(S.joint);
      persist_hi.add(S.hard_iron);
      persist_rec.add(S.best);
    }
  }

  /// Cruises below 0.85 that calibrated ellipses give with misses that
  /// persist as the model's do, summed over the cruises.
  double expectedPersistent(const MissPersistence& m) const {
    double sum = 0;
    for (const auto& sizes : cruise_segments) sum += calibratedBelowPersistent(sizes, m.persistence());
    return sum;
  }

  void addError(const AbError& e) {
    if (!errors.count(e.segment)) order.push_back(e.segment);
    ErrorPool& P = errors[e.segment];
    const double s2 = e.n * e.rms_deg * e.rms_deg;
    if (!std::isfinite(s2)) return;
    if (e.estimator == "grid") {
      P.n += e.n;
      P.grid2 += s2;
    } else if (e.estimator == "joint") {
      P.joint2 += s2;
    } else if (e.estimator == "hard_iron") {
      P.hi2 += s2;
    }
  }

  std::string ratios() const {
    std::string out;
    for (const auto& seg : order) {
      const ErrorPool& P = errors.at(seg);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%s%.2f/%.2f", out.empty() ? "" : " ",
                    std::sqrt(P.joint2 / P.grid2), std::sqrt(P.hi2 / P.grid2));
      out += buf;
    }
    return out;
  }

  void print(const std::string& name, int stations, std::size_t seeds, bool by_segment) const {
    std::printf(
        "%-16s %4d %6zu | %7.3f %7.3f %5u | %7.3f %7.3f %5u | %7.3f %7.3f %5u | %-26s | %6.1f | "
        "%d/%d/%d\n",
        name.c_str(), stations, seeds, joint.pooled(), joint.worst, joint.worst_seed,
        hard_iron.pooled(), hard_iron.worst, hard_iron.worst_seed, recommended.pooled(),
        recommended.worst, recommended.worst_seed, ratios().c_str(), lowest_speedup,
        joint.cruises_below, hard_iron.cruises_below, recommended.cruises_below);
    std::printf("  %-16s cruises below 0.85 that calibrated 95%% ellipses give: %.2f of %zu with "
                "independent stations, %.2f with whole segments missing\n",
                name.c_str(), expected.independent, seeds, expected.by_segment);
    std::printf("  %-16s ... with misses that run together as observed (P(a miss after a miss) "
                "%.2f / %.2f / %.2f): %.2f / %.2f / %.2f (joint / walk / recommended)\n",
                name.c_str(), persist_joint.persistence(), persist_hi.persistence(),
                persist_rec.persistence(), expectedPersistent(persist_joint),
                expectedPersistent(persist_hi), expectedPersistent(persist_rec));
    if (by_segment) printD2(name, d2_by_segment);
    if (second_segments > 0)
      std::printf("  %-16s the oscillation evidence with the second harmonic taken in %d of %d "
                  "segments\n",
                  name.c_str(), second_taken, second_segments);
    if (joint.cruises_without || hard_iron.cruises_without || recommended.cruises_without ||
        not_converged)
      std::printf("  cruises without ellipses: joint %d, hard-iron walk %d, recommended %d; "
                  "joint fit not converged on %d\n",
                  joint.cruises_without, hard_iron.cruises_without, recommended.cruises_without,
                  not_converged);
  }
};

/// One scenario over the seeds; false (printed) on a failure.
bool studyScenario(const std::string& name, const StudyOptions& o) {
  Scenario sc;
  if (!compasscal_bench::readStudyScenario("coverage_study", o.folder, name, &sc)) return false;
  ScenarioPool pool;
  for (unsigned seed : o.seeds) {
    RunOptions ro;
    ro.profiles = false;
    CruiseResult R;
    try {
      R = runCruise(studyCruise(sc, seed, o), ro);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "coverage_study: %s seed %u: %s\n", name.c_str(), seed, e.what());
      return false;
    }
    if (o.misses) printMisses(name, seed, R);
    pool.add(R, seed, o.by_segment);
  }
  pool.print(name, sc.totalStations(), o.seeds.size(), o.by_segment);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  StudyOptions o;
  if (!parseOptions(argc, argv, &o)) return 2;
  std::printf("%-16s %4s %6s | %7s %7s %5s | %7s %7s %5s | %7s %7s %5s | %-26s | %6s | %s\n",
              "scenario", "n", "seeds", "joint", "worst", "seed", "hi", "worst", "seed", "rec",
              "worst", "seed", "rms joint/grid, hi/grid", "t_g/t_j", "<0.85 j/hi/rec");
  for (const std::string& name : o.names)
    if (!studyScenario(name, o)) return 1;
  std::printf(
      "\njoint: fraction of stations whose true (a, b) (the first harmonic of the true C) lies\n"
      "inside the joint sinusoid's 95%% ellipse, pooled over the seeds; worst: the lowest cruise\n"
      "(seed); hi: the same for the hard-iron walk's field (b_f, b_r) against the simulated\n"
      "spurious field; rec: the recommended model's first harmonic (best_a/b); rms: sqrt of the station-weighted mean square (a, b) error per segment\n"
      "as a ratio to the grid's (hi: the hard-iron fit's first harmonic); t_g/t_j: lowest\n"
      "grid / joint sinusoid wall time over the seeds; <0.85: the number of cruises below\n"
      "0.85 (joint/hi/rec).\n");
  return 0;
}
