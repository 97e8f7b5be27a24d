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

void fieldHarmonic(double bf, double br, double H, double* a_deg, double* b_deg) {
  const ErrorHarmonics e =
      errorHarmonics([&](double act) { return compassReading(act, bf, br, H); });
  *a_deg = e.a;
  *b_deg = e.b;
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

SimulatedCruise simulateCruise(const Scenario& s, const ProgressFn& progress) {
  SimulatedCruise out;
  out.name = s.name;
  Rng rng(s.seed);
  // The up head draws from its own stream, so that adding it leaves the rest
  // of the cruise (down head, ocean, ship, SADCP) unchanged.
  Rng up_rng(s.seed ^ 0x9E3779B97F4A7C15ULL);
  const int N = s.totalStations();
  const auto positions = stationPositions(s, N);
  std::unique_ptr<MagneticField> field;
  if (!(s.fixed_H_nT > 0)) field = std::make_unique<MagneticField>(s.magnetic_model, s.magnetic_path);

  // SADCP cells
  std::vector<double> cell_depth;
  for (double z = s.sadcp_top_m; z <= s.sadcp_bottom_m + 1e-9; z += s.sadcp_cell_m)
    cell_depth.push_back(z);
  out.sadcp.source = "simulated";
  out.sadcp.cells = cell_depth.size();

  // slowly varying states across stations
  C bt = rng.complexNormal(s.barotropic_sd_ms);
  C surf = rng.complexNormal(s.surface_sd_ms);
  int group_left = 0;
  double group_dir = 0, group_speed = 0;
  const double kite_bias = rng.uniform(0, 360);
  double walk_a = 0, walk_b = 0;

  double t_station = s.start_time;
  int number = 0;
  for (std::size_t ci = 0; ci < s.compasses.size(); ++ci) {
    const CompassSpec& comp = s.compasses[ci];
    walk_a = walk_b = 0;
    for (int i = 0; i < comp.stations; ++i, ++number) {
      const double f = comp.stations > 1 ? static_cast<double>(i) / (comp.stations - 1) : 0.0;
      const double lat0 = positions[number].first, lon0 = positions[number].second;
      // --- magnetic field at the station
      double H = s.fixed_H_nT, D = s.fixed_declination_deg;
      if (field) {
        const MagneticElements e = field->at(t_station, lat0, lon0);
        H = e.horizontal_nT;
        D = e.declination_deg;
      }
      // --- compass error
      const double bf = comp.bf_start_nT + f * (comp.bf_end_nT - comp.bf_start_nT);
      const double br = comp.br_start_nT + f * (comp.br_end_nT - comp.br_start_nT);
      if (i > 0) {
        walk_a += rng.normal(comp.walk_sd_deg);
        walk_b += rng.normal(comp.walk_sd_deg);
      }
      const double a_walk = comp.a_start_deg + f * (comp.a_end_deg - comp.a_start_deg) + walk_a;
      const double b_walk = comp.b_start_deg + f * (comp.b_end_deg - comp.b_start_deg) + walk_b;
      if (comp.from_field && std::hypot(bf, br) >= H)
        throw std::runtime_error("scenario " + s.name + ": compass " + comp.name + " station " +
                                 std::to_string(number + 1) + ": spurious field " +
                                 std::to_string(std::hypot(bf, br)) + " nT >= H " +
                                 std::to_string(H) + " nT: the compass cannot cover 360 deg");
      const double up_bf =
          comp.up_bf_start_nT + f * (comp.up_bf_end_nT - comp.up_bf_start_nT);
      const double up_br =
          comp.up_br_start_nT + f * (comp.up_br_end_nT - comp.up_br_start_nT);
      if (s.up_looker && comp.up_from_field && std::hypot(up_bf, up_br) >= H)
        throw std::runtime_error("scenario " + s.name + ": compass " + comp.name + " station " +
                                 std::to_string(number + 1) + ": up-head spurious field " +
                                 std::to_string(std::hypot(up_bf, up_br)) + " nT >= H " +
                                 std::to_string(H) + " nT: the compass cannot cover 360 deg");
      double S[4];
      for (int i = 0; i < 4; ++i)
        S[i] = comp.soft_iron_start[i] + f * (comp.soft_iron_end[i] - comp.soft_iron_start[i]);
      const bool card = comp.from_field && (S[0] != 0 || S[1] != 0 || S[2] != 0 || S[3] != 0 ||
                                            comp.mounting_deg != 0);
      if (card) {
        const DeviationCard dc = deviationCardFromPhysics(S, bf, br, comp.mounting_deg);
        if (!HeadingModel::deviationCard(dc.constant_deg, dc.bf_nT, dc.br_nT, dc.soft_diag,
                                         dc.soft_off, H).valid())
          throw std::runtime_error("scenario " + s.name + ": compass " + comp.name + " station " +
                                   std::to_string(number + 1) +
                                   ": soft and hard iron too strong for H " + std::to_string(H) +
                                   " nT: the compass cannot cover 360 deg");
      }
      auto measured = [&](double actual_mag_deg) {
        return comp.from_field ? cardCompassReading(actual_mag_deg, S, bf, br, H, comp.mounting_deg)
                               : sinusoidCompassReading(actual_mag_deg, a_walk, b_walk);
      };

      // --- weather group and ship drift
      if (group_left <= 0) {
        group_left = rng.integer(s.group_min, s.group_max);
        group_dir = rng.uniform(0, 360);
        group_speed = std::max(0.02, s.drift_mean_ms + rng.normal(s.drift_sd_ms));
      }
      --group_left;
      const double speed = std::max(0.0, group_speed * (1.0 + 0.2 * rng.normal()));
      const double dir = group_dir + rng.normal(s.drift_direction_sd_deg);
      Motion mo;
      mo.drift = speed * alongBearing(dir);
      mo.osc = s.ship_oscillation_ms * alongBearing(rng.uniform(0, 360));
      mo.osc_period = rng.uniform(600, 1200);
      const double zmax = rng.uniform(s.depth_min_m, s.depth_max_m);
      const double z0 = 5.0;
      const double t_down = (zmax - z0) / s.winch_rate_ms;
      const double t_bottom = 120.0;
      mo.T = 2 * t_down + t_bottom;
      mo.lag = s.package_lag_m * rng.uniform(0.5, 1.5) *
               (std::abs(mo.drift) > 0 ? -mo.drift / std::abs(mo.drift) : C(1, 0));
      rng.uniform(0, 360);  // the draws of the former one-period pendulum, kept so
      rng.uniform(0.8, 1.2);  // that every other draw of a seed is as before
      // the swing: kSwingComponents periods log-uniform over [0.5, 2] x
      // pendulum_period_s, random directions and phases, their amplitudes
      // sharing pendulum_m^2 (random shares); from a stream of its own so
      // that the rest of the cruise is the same for any swing
      {
        Rng sw(s.seed * 0x2545F4914F6CDD1DULL + static_cast<std::uint64_t>(number) * 7919ULL);
        std::vector<double> share(kSwingComponents);
        double total = 0;
        for (double& x : share) total += x = sw.uniform(0.2, 1.0);
        mo.swing.clear();
        for (int i = 0; i < kSwingComponents; ++i) {
          Motion::Swing w;
          w.amp = s.pendulum_m * std::sqrt(share[i] / total) * alongBearing(sw.uniform(0, 360));
          w.period = s.pendulum_period_s * std::exp(sw.uniform(std::log(0.5), std::log(2.0)));
          w.phase = sw.uniform(0, kTwoPi);
          mo.swing.push_back(w);
        }
        // the flow that turns during the cast: a rate per station, normal
        // with sd drift.turn_deg_per_hour
        mo.turn_rad_s = s.drift_turn_deg_per_hour > 0
                            ? sw.normal(s.drift_turn_deg_per_hour) * kDegToRad / 3600.0
                            : 0.0;
      }

      // --- ocean (AR(1) across stations)
      bt = 0.8 * bt + std::sqrt(1 - 0.64) * rng.complexNormal(s.barotropic_sd_ms);
      surf = 0.9 * surf + std::sqrt(1 - 0.81) * rng.complexNormal(s.surface_sd_ms);
      Ocean oc;
      oc.barotropic = bt;
      oc.surface = surf;
      oc.decay_m = s.surface_decay_m;
      oc.tide_amp = s.tide_ms;
      oc.tide_dir = alongBearing(rng.uniform(0, 360));
      oc.tide_phase = rng.uniform(0, kTwoPi);
      oc.t0 = t_station;

      // --- package heading behaviour
      const bool fast = speed > s.fast_drift_ms;
      const bool fresh = number < s.fresh_wire_stations;
      const bool spin =
          fresh || rng.chance(fast ? s.spin_probability_fast : s.spin_probability_slow);
      const double turn_period =
          60.0 * rng.uniform(s.turn_period_min_min, s.turn_period_max_min);
      const double spin_sign = rng.chance(0.5) ? 1.0 : -1.0;
      const double heading0 = rng.uniform(0, 360);
      const double kite_offset = kite_bias + rng.normal(30.0);
      double wobble = 0;
      const double wobble_rho = std::exp(-s.ensemble_s / 30.0);

      auto depthAt = [&](double t) {
        if (t < t_down) return z0 + s.winch_rate_ms * t;
        if (t < t_down + t_bottom) return zmax;
        return zmax - s.winch_rate_ms * (t - t_down - t_bottom);
      };

      SimulatedStation st;
      st.number = number + 1;
      st.segment = comp.name;
      LadcpCast& cast = st.cast;
      cast.source = "simulated:" + s.name;
      cast.head = "down";
      cast.looks_down = true;
      for (int b = 0; b < s.bins; ++b) cast.bin_distance.push_back(s.first_bin_m + b * s.bin_m);
      const int J = static_cast<int>(std::floor(mo.T / s.ensemble_s)) + 1;
      const std::size_t B = s.bins;
      cast.time.reserve(J);
      cast.u.reserve(J * B);
      cast.v.reserve(J * B);
      cast.w.reserve(J * B);
      st.has_up = s.up_looker;
      if (st.has_up) {
        st.up.source = cast.source;
        st.up.head = "up";
        st.up.looks_down = false;
        st.up.bin_distance = cast.bin_distance;
      }
      for (int j = 0; j < J; ++j) {
        const double tr = std::min(j * s.ensemble_s, mo.T);
        const double t = t_station + tr;
        const double z = depthAt(tr);
        const C wpkg = mo.packageVelocity(tr);
        const C flow = oc.at(z, t) - wpkg;  // water past the package, true frame
        // actual magnetic heading of the package
        double actual;
        if (spin) {
          actual = heading0 + spin_sign * 360.0 * tr / turn_period +
                   20.0 * std::sin(kTwoPi * tr / 300.0);
        } else {
          wobble = wobble_rho * wobble +
                   std::sqrt(1 - wobble_rho * wobble_rho) * rng.normal(s.kite_wobble_deg);
          // the package's vane faces upstream: the flow comes from bearing(-flow)
          actual = bearingOf(-flow) - D + kite_offset + wobble;
        }
        actual = std::fmod(actual, 360.0);
        if (actual < 0) actual += 360.0;
        const double meas = measured(actual);
        const double pitch = 2.0 * std::sin(kTwoPi * tr / 13.0) + rng.normal(0.3);
        const double roll = 2.0 * std::cos(kTwoPi * tr / 11.0) + rng.normal(0.3);
        const double dzdt = tr < t_down ? s.winch_rate_ms
                            : tr < t_down + t_bottom ? 0.0 : -s.winch_rate_ms;
        measureEnsemble(cast, oc, wpkg, t, z, dzdt, actual, meas, pitch, roll, D, s, rng);
        if (st.has_up) {
          // the up head: same package, its compass turned by the mounting
          // azimuth; the package tilt seen in its axes (tilt vector rotated
          // by the azimuth); its own random stream.
          const double phi = s.up_heading_offset_deg * kDegToRad;
          double actual_up = std::fmod(actual + s.up_heading_offset_deg, 360.0);
          if (actual_up < 0) actual_up += 360.0;
          const double meas_up =
              comp.up_from_field ? compassReading(actual_up, up_bf, up_br, H) : actual_up;
          measureEnsemble(st.up, oc, wpkg, t, z, dzdt, actual_up, meas_up,
                          pitch * std::cos(phi) + roll * std::sin(phi),
                          -pitch * std::sin(phi) + roll * std::cos(phi), D, s, up_rng);
        }
      }
      // --- SADCP 5-minute profiles around the cast, ship positions
      const double sadcp_lo = t_station - 1800.0, sadcp_hi = t_station + mo.T + 1800.0;
      const auto& g = GeographicLib::Geodesic::WGS84();
      for (double tk = std::ceil(sadcp_lo / s.sadcp_interval_s) * s.sadcp_interval_s;
           tk <= sadcp_hi; tk += s.sadcp_interval_s) {
        const double tr = tk - t_station;
        C X = mo.shipPosition(std::max(0.0, std::min(tr, mo.T)));
        if (tr < 0) X += mo.shipVelocity(0) * tr;
        if (tr > mo.T) X += mo.shipVelocity(mo.T) * (tr - mo.T);
        double la = lat0, lo = lon0;
        if (std::abs(X) > 0)
          g.Direct(lat0, lon0, bearingOf(X), std::abs(X), la, lo);
        out.sadcp.time.push_back(tk);
        out.sadcp.lat.push_back(la);
        out.sadcp.lon.push_back(lo);
        for (double zc : cell_depth) {
          C mean(0, 0);
          const int M = 11;
          for (int m = 0; m < M; ++m)
            mean += oc.at(zc, tk - 0.5 * s.sadcp_interval_s + s.sadcp_interval_s * (m + 0.5) / M);
          mean /= static_cast<double>(M);
          mean += rng.complexNormal(s.sadcp_noise_ms);
          out.sadcp.depth.push_back(zc);
          out.sadcp.u.push_back(mean.real());
          out.sadcp.v.push_back(mean.imag());
        }
      }
      // --- truth
      TruthRow tr;
      tr.station = number + 1;
      tr.time = t_station;
      tr.lat = lat0;
      tr.lon = lon0;
      tr.segment = comp.name;
      tr.H_nT = H;
      tr.from_field = comp.from_field;
      tr.bf_nT = comp.from_field ? bf : 0;
      tr.br_nT = comp.from_field ? br : 0;
      if (comp.from_field) {
        const ErrorHarmonics e = errorHarmonics([&](double act) {
          return cardCompassReading(act, S, bf, br, H, comp.mounting_deg);
        });
        tr.a_deg = e.a;
        tr.b_deg = e.b;
        tr.c0_deg = e.c0;
        tr.a2_deg = e.a2;
        tr.b2_deg = e.b2;
        tr.has_card = card;
        for (int i = 0; i < 4; ++i) tr.soft_iron[i] = S[i];
        tr.mounting_deg = comp.mounting_deg;
      } else {
        tr.a_deg = a_walk;
        tr.b_deg = b_walk;
      }
      tr.amp_deg = std::hypot(tr.a_deg, tr.b_deg);
      tr.package = spin ? "spin" : "kite";
      tr.declination_deg = D;
      tr.drift_ms = speed;
      if (st.has_up) {
        tr.has_up = true;
        tr.up_bf_nT = comp.up_from_field ? up_bf : 0;
        tr.up_br_nT = comp.up_from_field ? up_br : 0;
        if (comp.up_from_field) fieldHarmonic(up_bf, up_br, H, &tr.up_a_deg, &tr.up_b_deg);
      }
      out.truth.push_back(tr);
      out.stations.push_back(std::move(st));
      if (progress) progress(number + 1, N);
      t_station += mo.T + std::max(0.5, s.station_interval_h + rng.normal(0.5)) * 3600.0;
    }
  }
  out.navigation = navigationFromSadcp(out.sadcp);
  return out;
}

}  // namespace compasscal
