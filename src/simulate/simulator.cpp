#include "compasscal/simulate/simulator.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <random>
#include <stdexcept>

#include <GeographicLib/Geodesic.hpp>

#include "compasscal/core/conventions.h"
#include "compasscal/io/magnetic_field.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/deviation_card.h"

namespace compasscal {

namespace {

using C = std::complex<double>;  // east + i north, true-north frame

constexpr double kTwoPi = 2.0 * kPi;

/// Unit vector (east, north) of a compass bearing in degrees.
C alongBearing(double deg) {
  return {std::sin(deg * kDegToRad), std::cos(deg * kDegToRad)};
}
/// Compass bearing in degrees [0, 360) of an (east, north) vector.
double bearingOf(C w) {
  double b = std::atan2(w.real(), w.imag()) * kRadToDeg;
  return b < 0 ? b + 360.0 : b;
}

struct Rng {
  explicit Rng(std::uint64_t seed) : gen(seed) {}
  std::mt19937_64 gen;
  double normal(double sd = 1.0) { return std::normal_distribution<double>(0, sd)(gen); }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen);
  }
  C complexNormal(double sd) { return {normal(sd), normal(sd)}; }
  bool chance(double p) { return uniform(0, 1) < p; }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
};

/// Station positions equally spaced along the waypoint track (geodesics).
std::vector<std::pair<double, double>> stationPositions(const Scenario& s, int n) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  std::vector<double> seg_len;
  double total = 0;
  for (std::size_t i = 0; i + 1 < s.track.size(); ++i) {
    double d, a1, a2;
    g.Inverse(s.track[i].first, s.track[i].second, s.track[i + 1].first,
              s.track[i + 1].second, d, a1, a2);
    seg_len.push_back(d);
    total += d;
  }
  std::vector<std::pair<double, double>> out;
  for (int k = 0; k < n; ++k) {
    if (seg_len.empty() || total == 0) {
      out.push_back(s.track.front());
      continue;
    }
    double along = n > 1 ? total * k / (n - 1) : 0.0;
    std::size_t i = 0;
    while (i + 1 < seg_len.size() && along > seg_len[i]) {
      along -= seg_len[i];
      ++i;
    }
    double d, a1, a2, la, lo;
    g.Inverse(s.track[i].first, s.track[i].second, s.track[i + 1].first,
              s.track[i + 1].second, d, a1, a2);
    g.Direct(s.track[i].first, s.track[i].second, a1, std::min(along, d), la, lo);
    out.emplace_back(la, lo);
  }
  return out;
}

/// The ocean at one station: barotropic + surface-intensified + tide.
struct Ocean {
  C barotropic, surface, tide_dir;
  double decay_m = 400, tide_amp = 0, tide_phase = 0, t0 = 0;
  C at(double z, double t) const {
    const double w = kTwoPi / (12.42 * 3600.0);
    return barotropic + surface * std::exp(-z / decay_m) +
           tide_dir * (tide_amp * std::cos(w * (t - t0) + tide_phase));
  }
};

/// Components of the package's swing (Motion::swing).
constexpr int kSwingComponents = 4;

/// Ship and package kinematics relative to the station origin (metres).
struct Motion {
  C drift;                 // mean ship velocity over ground, m/s
  C osc;                   // ship oscillation amplitude, m/s
  double osc_period = 900; // s
  double turn_rad_s = 0;   // the drift's direction turns at this rate (rad/s)
  C lag;                   // package offset amplitude, m
  /// The package's swing under the ship: a sum of components (amplitude m,
  /// period s, phase rad), broadband rather than one pendulum period.
  struct Swing {
    C amp;
    double period = 40, phase = 0;
  };
  std::vector<Swing> swing;
  double T = 1;            // cast duration, s
  /// exp(i turn t): the drift's turn by time t (complex east + i north; a
  /// positive rate turns it counterclockwise)
  C turned(double t) const { return std::polar(1.0, turn_rad_s * t); }
  C shipPosition(double t) const {
    const double w = kTwoPi / osc_period;
    const C along = std::fabs(turn_rad_s) > 1e-12
                        ? (turned(t) - 1.0) / C(0, turn_rad_s)  // integral of exp(i turn t)
                        : C(t, 0);
    return drift * along + osc * ((1.0 - std::cos(w * t)) / w);
  }
  C shipVelocity(double t) const {
    return drift * turned(t) + osc * std::sin(kTwoPi * t / osc_period);
  }
  /// Package offset from the ship: zero at the start and end of the cast.
  C offsetVelocity(double t) const {
    if (t <= 0 || t >= T) {
      // outside the cast the package is on deck
      return {0, 0};
    }
    const double s = std::sin(kPi * t / T), c = std::cos(kPi * t / T);
    C shape = lag, rate(0, 0);
    for (const Swing& w : swing) {
      const double wp = kTwoPi / w.period;
      shape += w.amp * std::sin(wp * t + w.phase);
      rate += w.amp * (wp * std::cos(wp * t + w.phase));
    }
    return (kPi / T) * c * shape + s * rate;
  }
  C packageVelocity(double t) const { return shipVelocity(t) + offsetVelocity(t); }
};

/// Side-lobe limit of a 20 deg Janus head looking up at package depth z:
/// echoes from bins shallower than z (1 - cos 20 deg) are swamped by the
/// surface reflection; such bins (and bins above the surface) are bad.
constexpr double kSideLobeFraction = 0.0603073792;  // 1 - cos(20 deg)

/// One ensemble of one head: appends time, package depth z (m), measured
/// heading, pitch, roll and one value per bin of cast.bin_distance (below the
/// package when cast.looks_down, above it otherwise) of the water velocity
/// relative to the package as the head records it: the true relative flow
/// (ocean at the bin depth minus package velocity wpkg, true frame, plus ping
/// noise) seen in the head's axes (actual magnetic heading actual_deg) and
/// turned into earth axes with its measured heading measured_deg; w = dzdt
/// (m/s, the package's descent rate seen as upward water) plus noise.  D is
/// the declination (deg).  Random draws per bin, in this order: dropout,
/// then (if kept) east and north noise, then vertical noise.
void measureEnsemble(LadcpCast& cast, const Ocean& oc, C wpkg, double t, double z, double dzdt,
                     double actual_deg, double measured_deg, double pitch_deg,
                     double roll_deg, double D, const Scenario& s, Rng& rng) {
  cast.time.push_back(t);
  cast.depth.push_back(z);
  cast.heading.push_back(measured_deg);
  cast.pitch.push_back(pitch_deg);
  cast.roll.push_back(roll_deg);
  for (std::size_t b = 0; b < cast.bin_distance.size(); ++b) {
    const double zb = cast.looks_down ? z + cast.bin_distance[b] : z - cast.bin_distance[b];
    if (rng.chance(s.dropout) || (!cast.looks_down && zb < kSideLobeFraction * z)) {
      cast.u.push_back(NAN);
      cast.v.push_back(NAN);
      cast.w.push_back(NAN);
      continue;
    }
    const C rel = oc.at(zb, t) - wpkg + rng.complexNormal(s.ping_noise_ms);
    // The instrument measures rel in its own axes: angle from the head's
    // forward axis = magnetic bearing - actual heading; it then turns that
    // into earth axes with the *measured* heading.
    const double rel_mag_bearing = bearingOf(rel) - D;
    const double angle_in_package = rel_mag_bearing - actual_deg;
    const C recorded = std::abs(rel) * alongBearing(measured_deg + angle_in_package);
    cast.u.push_back(recorded.real());
    cast.v.push_back(recorded.imag());
    cast.w.push_back(dzdt + rng.normal(s.ping_noise_ms));
  }
}

/// Harmonics of C(theta_M) = theta_A - theta_M of a compass whose reading
/// at actual heading theta_A is reading(theta_A), computed from the compass
/// physics itself (not from a model formula): the reading sampled over
/// actual headings, C integrated over theta_M by the trapezoid rule.
/// Returns the mean c0 and the first and second harmonics (deg).
struct ErrorHarmonics {
  double c0 = 0, a = 0, b = 0, a2 = 0, b2 = 0;
};
template <typename Reading>
ErrorHarmonics errorHarmonics(const Reading& reading) {
  const int M = 3600;
  std::vector<std::pair<double, double>> pairs;  // (measured, correction)
  pairs.reserve(M);
  for (int m = 0; m < M; ++m) {
    const double act = 360.0 * m / M;
    const double me = reading(act);
    double c = act - me;
    c = std::fmod(c + 540.0, 360.0) - 180.0;
    pairs.emplace_back(me, c);
  }
  std::sort(pairs.begin(), pairs.end());
  double s[5] = {0, 0, 0, 0, 0};  // integrals of C times 1, cos, sin, cos 2, sin 2
  for (std::size_t m = 0; m < pairs.size(); ++m) {
    const auto& p0 = pairs[m];
    const auto& p1 = pairs[(m + 1) % pairs.size()];
    double d = p1.first - p0.first;
    if (d < 0) d += 360.0;
    const double th0 = p0.first * kDegToRad, th1 = (p0.first + d) * kDegToRad;
    const double f0[5] = {1, std::cos(th0), std::sin(th0), std::cos(2 * th0), std::sin(2 * th0)};
    const double f1[5] = {1, std::cos(th1), std::sin(th1), std::cos(2 * th1), std::sin(2 * th1)};
    for (int i = 0; i < 5; ++i) s[i] += 0.5 * d * (p0.second * f0[i] + p1.second * f1[i]);
  }
  return {s[0] / 360.0, s[1] / 180.0, s[2] / 180.0, s[3] / 180.0, s[4] / 180.0};
}

}  // namespace

double compassReading(double actual_deg, double bf, double br, double H) {
  const double no_soft_iron[4] = {0, 0, 0, 0};
  return cardCompassReading(actual_deg, no_soft_iron, bf, br, H, 0.0);
}

double cardCompassReading(double package_deg, const double S[4], double bf, double br, double H,
                          double mounting_deg) {
  const double ta = (package_deg - mounting_deg) * kDegToRad;  // the compass's own heading
  // Earth's field in the compass's axes (forward, starboard): H cos, -H sin;
  // soft iron S acts on it, the hard-iron field adds; the compass takes
  // atan2(-starboard, forward).
  const double hf = H * std::cos(ta), hs = -H * std::sin(ta);
  const double forward = (1 + S[0]) * hf + S[1] * hs + bf;
  const double starboard = S[2] * hf + (1 + S[3]) * hs + br;
  double m = std::atan2(-starboard, forward) * kRadToDeg;
  return m < 0 ? m + 360.0 : m;
}

double sinusoidCompassReading(double actual_deg, double a_deg, double b_deg) {
  if (std::hypot(a_deg, b_deg) >= 57.0)
    throw std::invalid_argument("sinusoid amplitude must be below 57 deg for a unique compass reading");
  // g(m) = m + a cos m + b sin m - actual is increasing: bisection on a bracket
  auto g = [&](double m) {
    const double r = m * kDegToRad;
    return m + a_deg * std::cos(r) + b_deg * std::sin(r) - actual_deg;
  };
  double lo = actual_deg - 60.0, hi = actual_deg + 60.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) > 0 ? hi : lo) = mid;
  }
  double m = std::fmod(0.5 * (lo + hi), 360.0);
  return m < 0 ? m + 360.0 : m;
}

namespace {

/// The compass of one station: the field there and the compass's error.
struct StationCompass {
  double H = 0, D = 0;         ///< horizontal field (nT), declination (deg)
  double bf = 0, br = 0;       ///< spurious field, nT (from_field)
  double a_walk = 0, b_walk = 0;  ///< sinusoid error, deg (not from_field)
  double up_bf = 0, up_br = 0;    ///< the up head's spurious field, nT
  double S[4] = {0, 0, 0, 0};     ///< soft iron, row-major
  double up_S[4] = {0, 0, 0, 0};  ///< the up head's soft iron
  bool card = false;              ///< soft iron or a mounting offset
};

[[noreturn]] void cannotCover(const Scenario& s, const CompassSpec& comp, int number,
                              const std::string& what) {
  throw std::runtime_error("scenario " + s.name + ": compass " + comp.name + " station " +
                           std::to_string(number + 1) + ": " + what +
                           ": the compass cannot cover 360 deg");
}

/// A compass's random walks so far: its (a, b) walk (deg) and its
/// spurious field's (nT), and when its last station was (UTC s).
struct CompassWalk {
  double ab_deg[2] = {0, 0};
  double field_nT[2] = {0, 0};
  double t_last = 0;
};

/// The field at the station and the compass's error at fraction f of its
/// segment (walk: the compass's random walks so far, advanced unless i = 0;
/// the field's only where it has a step, so that the draws of a cruise
/// without one are as they were).
StationCompass stationCompass(const Scenario& s, const CompassSpec& comp, int i, double f,
                              int number, const MagneticField* field, double t, double lat,
                              double lon, Rng& rng, CompassWalk* walk) {
  StationCompass k;
  k.H = s.fixed_H_nT;
  k.D = s.fixed_declination_deg;
  if (field) {
    const MagneticElements e = field->at(t, lat, lon);
    k.H = e.horizontal_nT;
    k.D = e.declination_deg;
  }
  if (i > 0) {
    walk->ab_deg[0] += rng.normal(comp.walk_sd_deg);
    walk->ab_deg[1] += rng.normal(comp.walk_sd_deg);
    if (comp.field_walk_nT_per_sqrt_day > 0) {
      const double sd = comp.field_walk_nT_per_sqrt_day *
                        std::sqrt(std::max(0.0, t - walk->t_last) / 86400.0);
      walk->field_nT[0] += rng.normal(sd);
      walk->field_nT[1] += rng.normal(sd);
    }
  }
  walk->t_last = t;
  k.bf = comp.bf_start_nT + f * (comp.bf_end_nT - comp.bf_start_nT) + walk->field_nT[0];
  k.br = comp.br_start_nT + f * (comp.br_end_nT - comp.br_start_nT) + walk->field_nT[1];
  k.a_walk = comp.a_start_deg + f * (comp.a_end_deg - comp.a_start_deg) + walk->ab_deg[0];
  k.b_walk = comp.b_start_deg + f * (comp.b_end_deg - comp.b_start_deg) + walk->ab_deg[1];
  if (comp.from_field && std::hypot(k.bf, k.br) >= k.H)
    cannotCover(s, comp, number,
                "spurious field " + std::to_string(std::hypot(k.bf, k.br)) + " nT >= H " +
                    std::to_string(k.H) + " nT");
  k.up_bf = comp.up_bf_start_nT + f * (comp.up_bf_end_nT - comp.up_bf_start_nT);
  k.up_br = comp.up_br_start_nT + f * (comp.up_br_end_nT - comp.up_br_start_nT);
  if (s.up_looker && comp.up_from_field && std::hypot(k.up_bf, k.up_br) >= k.H)
    cannotCover(s, comp, number,
                "up-head spurious field " + std::to_string(std::hypot(k.up_bf, k.up_br)) +
                    " nT >= H " + std::to_string(k.H) + " nT");
  for (int n = 0; n < 4; ++n) {
    k.S[n] = comp.soft_iron_start[n] + f * (comp.soft_iron_end[n] - comp.soft_iron_start[n]);
    k.up_S[n] =
        comp.up_soft_iron_start[n] + f * (comp.up_soft_iron_end[n] - comp.up_soft_iron_start[n]);
  }
  const bool up_soft = k.up_S[0] != 0 || k.up_S[1] != 0 || k.up_S[2] != 0 || k.up_S[3] != 0;
  if (s.up_looker && comp.up_from_field && up_soft) {
    const DeviationCard dc = deviationCardFromPhysics(k.up_S, k.up_bf, k.up_br, 0.0);
    if (!HeadingModel::deviationCard(dc.constant_deg, dc.bf_nT, dc.br_nT, dc.soft_diag,
                                     dc.soft_off, k.H).valid())
      cannotCover(s, comp, number, "up-head soft and hard iron too strong for H " +
                                       std::to_string(k.H) + " nT");
  }
  k.card = comp.from_field && (k.S[0] != 0 || k.S[1] != 0 || k.S[2] != 0 || k.S[3] != 0 ||
                               comp.mounting_deg != 0);
  if (k.card) {
    const DeviationCard dc = deviationCardFromPhysics(k.S, k.bf, k.br, comp.mounting_deg);
    if (!HeadingModel::deviationCard(dc.constant_deg, dc.bf_nT, dc.br_nT, dc.soft_diag,
                                     dc.soft_off, k.H).valid())
      cannotCover(s, comp, number, "soft and hard iron too strong for H " + std::to_string(k.H) +
                                       " nT");
  }
  return k;
}

/// The ship's drift: stations come in weather groups of one drift.
struct DriftGroup {
  int left = 0;
  double dir = 0, speed = 0;
};

/// The cast's depths and durations.
struct CastProfile {
  double zmax = 0, z0 = 5.0, t_down = 0, t_bottom = 120.0;
  double depthAt(double t, double winch_rate_ms) const {
    if (t < t_down) return z0 + winch_rate_ms * t;
    if (t < t_down + t_bottom) return zmax;
    return zmax - winch_rate_ms * (t - t_down - t_bottom);
  }
};

/// kSwingComponents periods log-uniform over [0.5, 2] x pendulum_period_s,
/// random directions and phases, their amplitudes sharing pendulum_m^2
/// (random shares); from a stream of its own so that the rest of the cruise
/// is the same for any swing.  Also the flow's turn during the cast: a rate
/// per station, normal with sd drift.turn_deg_per_hour.
void drawSwing(const Scenario& s, int number, Motion* mo) {
  Rng sw(s.seed * 0x2545F4914F6CDD1DULL + static_cast<std::uint64_t>(number) * 7919ULL);
  std::vector<double> share(kSwingComponents);
  double total = 0;
  for (double& x : share) total += x = sw.uniform(0.2, 1.0);
  mo->swing.clear();
  for (int i = 0; i < kSwingComponents; ++i) {
    Motion::Swing w;
    w.amp = s.pendulum_m * std::sqrt(share[i] / total) * alongBearing(sw.uniform(0, 360));
    w.period = s.pendulum_period_s * std::exp(sw.uniform(std::log(0.5), std::log(2.0)));
    w.phase = sw.uniform(0, kTwoPi);
    mo->swing.push_back(w);
  }
  mo->turn_rad_s = s.drift_turn_deg_per_hour > 0
                       ? sw.normal(s.drift_turn_deg_per_hour) * kDegToRad / 3600.0
                       : 0.0;
}

/// The ship's and the package's motion during one cast; *speed: the drift, m/s.
Motion drawMotion(const Scenario& s, int number, Rng& rng, DriftGroup* group, CastProfile* prof,
                  double* speed) {
  if (group->left <= 0) {
    group->left = rng.integer(s.group_min, s.group_max);
    group->dir = rng.uniform(0, 360);
    group->speed = std::max(0.02, s.drift_mean_ms + rng.normal(s.drift_sd_ms));
  }
  --group->left;
  *speed = std::max(0.0, group->speed * (1.0 + 0.2 * rng.normal()));
  const double dir = group->dir + rng.normal(s.drift_direction_sd_deg);
  Motion mo;
  mo.drift = *speed * alongBearing(dir);
  mo.osc = s.ship_oscillation_ms * alongBearing(rng.uniform(0, 360));
  mo.osc_period = rng.uniform(600, 1200);
  prof->zmax = rng.uniform(s.depth_min_m, s.depth_max_m);
  prof->t_down = (prof->zmax - prof->z0) / s.winch_rate_ms;
  mo.T = 2 * prof->t_down + prof->t_bottom;
  mo.lag = s.package_lag_m * rng.uniform(0.5, 1.5) *
           (std::abs(mo.drift) > 0 ? -mo.drift / std::abs(mo.drift) : C(1, 0));
  rng.uniform(0, 360);    // the draws of the former one-period pendulum, kept so
  rng.uniform(0.8, 1.2);  // that every other draw of a seed is as before
  drawSwing(s, number, &mo);
  return mo;
}

/// The ocean at the station (AR(1) across stations in *bt and *surf).
Ocean drawOcean(const Scenario& s, double t_station, Rng& rng, C* bt, C* surf) {
  *bt = 0.8 * *bt + std::sqrt(1 - 0.64) * rng.complexNormal(s.barotropic_sd_ms);
  *surf = 0.9 * *surf + std::sqrt(1 - 0.81) * rng.complexNormal(s.surface_sd_ms);
  Ocean oc;
  oc.barotropic = *bt;
  oc.surface = *surf;
  oc.decay_m = s.surface_decay_m;
  oc.tide_amp = s.tide_ms;
  oc.tide_dir = alongBearing(rng.uniform(0, 360));
  oc.tide_phase = rng.uniform(0, kTwoPi);
  oc.t0 = t_station;
  return oc;
}

/// How the package turns during the cast: spinning or kiting in the flow.
struct PackageTurning {
  bool spin = false;
  double turn_period = 0, spin_sign = 1, heading0 = 0, kite_offset = 0;
};

PackageTurning drawTurning(const Scenario& s, int number, double speed, double kite_bias,
                           Rng& rng) {
  PackageTurning p;
  const bool fast = speed > s.fast_drift_ms;
  const bool fresh = number < s.fresh_wire_stations;
  p.spin = fresh || rng.chance(fast ? s.spin_probability_fast : s.spin_probability_slow);
  p.turn_period = 60.0 * rng.uniform(s.turn_period_min_min, s.turn_period_max_min);
  p.spin_sign = rng.chance(0.5) ? 1.0 : -1.0;
  p.heading0 = rng.uniform(0, 360);
  p.kite_offset = kite_bias + rng.normal(30.0);
  return p;
}

/// An empty cast of the scenario's bins, looking down or up.
LadcpCast emptyCast(const Scenario& s, bool down) {
  LadcpCast cast;
  cast.source = "simulated:" + s.name;
  cast.head = down ? "down" : "up";
  cast.looks_down = down;
  for (int b = 0; b < s.bins; ++b) cast.bin_distance.push_back(s.first_bin_m + b * s.bin_m);
  return cast;
}

/// Everything one station's ensembles depend on.
struct StationDraws {
  const CompassSpec* comp;
  StationCompass compass;
  Motion motion;
  CastProfile profile;
  Ocean ocean;
  PackageTurning turning;
  double t_station = 0;
};

/// The down (and up) head's ensembles of the cast.
void simulateEnsembles(const Scenario& s, const StationDraws& d, Rng& rng, Rng& up_rng,
                       SimulatedStation* st) {
  const CompassSpec& comp = *d.comp;
  const StationCompass& k = d.compass;
  const Motion& mo = d.motion;
  const PackageTurning& pt = d.turning;
  auto measured = [&](double actual_mag_deg) {
    return comp.from_field ? cardCompassReading(actual_mag_deg, k.S, k.bf, k.br, k.H,
                                                comp.mounting_deg)
                           : sinusoidCompassReading(actual_mag_deg - comp.mounting_deg,
                                                    k.a_walk, k.b_walk);
  };
  LadcpCast& cast = st->cast;
  const int J = static_cast<int>(std::floor(mo.T / s.ensemble_s)) + 1;
  const std::size_t B = s.bins;
  cast.time.reserve(J);
  cast.u.reserve(J * B);
  cast.v.reserve(J * B);
  cast.w.reserve(J * B);
  double wobble = 0;
  const double wobble_rho = std::exp(-s.ensemble_s / 30.0);
  const CastProfile& prof = d.profile;
  for (int j = 0; j < J; ++j) {
    const double tr = std::min(j * s.ensemble_s, mo.T);
    const double t = d.t_station + tr;
    const double z = prof.depthAt(tr, s.winch_rate_ms);
    const C wpkg = mo.packageVelocity(tr);
    const C flow = d.ocean.at(z, t) - wpkg;  // water past the package, true frame
    // actual magnetic heading of the package
    double actual;
    if (pt.spin) {
      actual = pt.heading0 + pt.spin_sign * 360.0 * tr / pt.turn_period +
               20.0 * std::sin(kTwoPi * tr / 300.0);
    } else {
      wobble = wobble_rho * wobble +
               std::sqrt(1 - wobble_rho * wobble_rho) * rng.normal(s.kite_wobble_deg);
      // the package's vane faces upstream: the flow comes from bearing(-flow)
      actual = bearingOf(-flow) - k.D + pt.kite_offset + wobble;
    }
    actual = std::fmod(actual, 360.0);
    if (actual < 0) actual += 360.0;
    const double meas = measured(actual);
    const double pitch = 2.0 * std::sin(kTwoPi * tr / 13.0) + rng.normal(0.3);
    const double roll = 2.0 * std::cos(kTwoPi * tr / 11.0) + rng.normal(0.3);
    const double dzdt = tr < prof.t_down                  ? s.winch_rate_ms
                        : tr < prof.t_down + prof.t_bottom ? 0.0
                                                          : -s.winch_rate_ms;
    measureEnsemble(cast, d.ocean, wpkg, t, z, dzdt, actual, meas, pitch, roll, k.D, s, rng);
    if (st->has_up) {
      // the up head: same package, its compass turned by the mounting
      // azimuth; the package tilt seen in its axes (tilt vector rotated
      // by the azimuth); its own random stream.
      const double phi = s.up_heading_offset_deg * kDegToRad;
      double actual_up = std::fmod(actual + s.up_heading_offset_deg, 360.0);
      if (actual_up < 0) actual_up += 360.0;
      const double meas_up =
          comp.up_from_field ? cardCompassReading(actual_up, k.up_S, k.up_bf, k.up_br, k.H, 0.0)
                             : actual_up;
      measureEnsemble(st->up, d.ocean, wpkg, t, z, dzdt, actual_up, meas_up,
                      pitch * std::cos(phi) + roll * std::sin(phi),
                      -pitch * std::sin(phi) + roll * std::cos(phi), k.D, s, up_rng);
    }
  }
}

/// The SADCP's 5-minute profiles from 30 min before to 30 min after the
/// cast, and the ship's positions.
void simulateSadcp(const Scenario& s, const StationDraws& d, double lat0, double lon0,
                   const std::vector<double>& cell_depth, Rng& rng, SadcpProfiles* sadcp) {
  const Motion& mo = d.motion;
  const double t_station = d.t_station;
  const double sadcp_lo = t_station - 1800.0, sadcp_hi = t_station + mo.T + 1800.0;
  const auto& g = GeographicLib::Geodesic::WGS84();
  for (double tk = std::ceil(sadcp_lo / s.sadcp_interval_s) * s.sadcp_interval_s;
       tk <= sadcp_hi; tk += s.sadcp_interval_s) {
    const double tr = tk - t_station;
    C X = mo.shipPosition(std::max(0.0, std::min(tr, mo.T)));
    if (tr < 0) X += mo.shipVelocity(0) * tr;
    if (tr > mo.T) X += mo.shipVelocity(mo.T) * (tr - mo.T);
    double la = lat0, lo = lon0;
    if (std::abs(X) > 0) g.Direct(lat0, lon0, bearingOf(X), std::abs(X), la, lo);
    sadcp->time.push_back(tk);
    sadcp->lat.push_back(la);
    sadcp->lon.push_back(lo);
    for (double zc : cell_depth) {
      C mean(0, 0);
      const int M = 11;
      for (int m = 0; m < M; ++m) {
        const double t = tk - 0.5 * s.sadcp_interval_s + s.sadcp_interval_s * (m + 0.5) / M;
        const C ocean = d.ocean.at(zc, t);
        if (s.sadcp_misalignment_deg == 0) {  // the ocean exactly, as before the option
          mean += ocean;                        // (ship + (ocean - ship) rounds in the last bit)
          continue;
        }
        // measured relative to the ship, turned by the misalignment; the
        // ship's velocity (constant beyond the cast) added back exact
        const C ship = mo.shipVelocity(std::max(0.0, std::min(t - t_station, mo.T)));
        mean += ship + applyHeadingError(ocean - ship, s.sadcp_misalignment_deg);
      }
      mean /= static_cast<double>(M);
      mean += rng.complexNormal(s.sadcp_noise_ms);
      sadcp->depth.push_back(zc);
      sadcp->u.push_back(mean.real());
      sadcp->v.push_back(mean.imag());
    }
  }
}

/// What the simulator knows of the station: its compass's true error.
TruthRow truthRow(const StationDraws& d, int number, double lat0, double lon0, double speed,
                  bool has_up) {
  const CompassSpec& comp = *d.comp;
  const StationCompass& k = d.compass;
  TruthRow tr;
  tr.station = number + 1;
  tr.time = d.t_station;
  tr.lat = lat0;
  tr.lon = lon0;
  tr.segment = comp.name;
  tr.H_nT = k.H;
  tr.from_field = comp.from_field;
  tr.bf_nT = comp.from_field ? k.bf : 0;
  tr.br_nT = comp.from_field ? k.br : 0;
  if (comp.from_field) {
    const ErrorHarmonics e = errorHarmonics([&](double act) {
      return cardCompassReading(act, k.S, k.bf, k.br, k.H, comp.mounting_deg);
    });
    tr.a_deg = e.a;
    tr.b_deg = e.b;
    tr.c0_deg = e.c0;
    tr.a2_deg = e.a2;
    tr.b2_deg = e.b2;
    tr.has_card = k.card;
    for (int i = 0; i < 4; ++i) tr.soft_iron[i] = k.S[i];
    tr.mounting_deg = comp.mounting_deg;
  } else {
    // C = mounting + a cos + b sin of the measured heading, exactly
    tr.a_deg = k.a_walk;
    tr.b_deg = k.b_walk;
    tr.c0_deg = comp.mounting_deg;
    tr.mounting_deg = comp.mounting_deg;
  }
  tr.amp_deg = std::hypot(tr.a_deg, tr.b_deg);
  tr.package = d.turning.spin ? "spin" : "kite";
  tr.declination_deg = k.D;
  tr.drift_ms = speed;
  tr.package_offset_east_m = d.motion.lag.real();
  tr.package_offset_north_m = d.motion.lag.imag();
  tr.cast_s = d.motion.T;
  if (has_up) {
    tr.has_up = true;
    tr.up_bf_nT = comp.up_from_field ? k.up_bf : 0;
    tr.up_br_nT = comp.up_from_field ? k.up_br : 0;
    if (comp.up_from_field) {  // the first harmonic of its error (soft iron included)
      const ErrorHarmonics e = errorHarmonics([&](double act) {
        return cardCompassReading(act, k.up_S, k.up_bf, k.up_br, k.H, 0.0);
      });
      tr.up_a_deg = e.a;
      tr.up_b_deg = e.b;
    }
  }
  return tr;
}

/// The state carried from one station to the next.
struct CruiseState {
  /// The up head draws from its own stream, so that adding it leaves the
  /// rest of the cruise (down head, ocean, ship, SADCP) unchanged.
  explicit CruiseState(std::uint64_t seed) : rng(seed), up_rng(seed ^ 0x9E3779B97F4A7C15ULL) {}
  Rng rng, up_rng;
  C bt, surf;          ///< barotropic and surface flow, AR(1) across stations
  DriftGroup group;
  double kite_bias = 0;
  CompassWalk walk;  ///< the compass's random walks
  double t_station = 0;
  int number = 0;
};

/// One station (number st.number) of compass comp at fraction f of its segment.
void simulateStation(const Scenario& s, const CompassSpec& comp, int i, double f,
                     const std::pair<double, double>& position, const MagneticField* field,
                     const std::vector<double>& cell_depth, CruiseState* cs,
                     SimulatedCruise* out) {
  const double lat0 = position.first, lon0 = position.second;
  StationDraws d;
  d.comp = &comp;
  d.t_station = cs->t_station;
  d.compass = stationCompass(s, comp, i, f, cs->number, field, cs->t_station, lat0, lon0,
                             cs->rng, &cs->walk);
  double speed = 0;
  d.motion = drawMotion(s, cs->number, cs->rng, &cs->group, &d.profile, &speed);
  d.ocean = drawOcean(s, cs->t_station, cs->rng, &cs->bt, &cs->surf);
  d.turning = drawTurning(s, cs->number, speed, cs->kite_bias, cs->rng);
  SimulatedStation st;
  st.number = cs->number + 1;
  st.segment = comp.name;
  st.cast = emptyCast(s, true);
  st.has_up = s.up_looker;
  if (st.has_up) st.up = emptyCast(s, false);
  simulateEnsembles(s, d, cs->rng, cs->up_rng, &st);
  simulateSadcp(s, d, lat0, lon0, cell_depth, cs->rng, &out->sadcp);
  out->truth.push_back(truthRow(d, cs->number, lat0, lon0, speed, st.has_up));
  out->stations.push_back(std::move(st));
  cs->t_station +=
      d.motion.T + std::max(0.5, s.station_interval_h + cs->rng.normal(0.5)) * 3600.0;
}

}  // namespace

SimulatedCruise simulateCruise(const Scenario& s, const ProgressFn& progress) {
  SimulatedCruise out;
  out.name = s.name;
  CruiseState cs(s.seed);
  const int N = s.totalStations();
  const auto positions = stationPositions(s, N);
  std::unique_ptr<MagneticField> field;
  if (!(s.fixed_H_nT > 0)) field = std::make_unique<MagneticField>(s.magnetic_model, s.magnetic_path);
  std::vector<double> cell_depth;  // SADCP cells
  for (double z = s.sadcp_top_m; z <= s.sadcp_bottom_m + 1e-9; z += s.sadcp_cell_m)
    cell_depth.push_back(z);
  out.sadcp.source = "simulated";
  out.sadcp.cells = cell_depth.size();
  // slowly varying states across stations
  cs.bt = cs.rng.complexNormal(s.barotropic_sd_ms);
  cs.surf = cs.rng.complexNormal(s.surface_sd_ms);
  cs.kite_bias = cs.rng.uniform(0, 360);
  cs.t_station = s.start_time;
  for (const CompassSpec& comp : s.compasses) {
    cs.walk = CompassWalk{};
    for (int i = 0; i < comp.stations; ++i, ++cs.number) {
      const double f = comp.stations > 1 ? static_cast<double>(i) / (comp.stations - 1) : 0.0;
      simulateStation(s, comp, i, f, positions[cs.number], field.get(), cell_depth, &cs, &out);
      if (progress) progress(cs.number + 1, N);
    }
  }
  out.navigation = navigationFromSadcp(out.sadcp);
  return out;
}

}  // namespace compasscal
