#include "compasscal/app/raw_station.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/core/navigation.h"
#include "compasscal/io/pd0_cast.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/core/pressure_depth.h"
#include "compasscal/reduce/time_alignment.h"

namespace compasscal {

namespace {

constexpr double kPairMaxS = 2.0;  ///< ensembles of two heads pair within this, s

/// Advance k (from its last value: t increases between calls) to the
/// ensemble of `time` nearest to t; true when that one is within kPairMaxS.
bool pairInTime(const std::vector<double>& time, double t, std::size_t* k) {
  while (*k + 1 < time.size() && std::fabs(time[*k + 1] - t) <= std::fabs(time[*k] - t)) ++*k;
  return *k < time.size() && std::fabs(time[*k] - t) <= kPairMaxS;
}

/// Where a cast's compass reads one value at every ensemble (to the 0.01
/// deg of PD0): "<path>: the compass heading is H deg at every one of its N
/// ensembles: a stuck or disconnected compass"; "" where it moves.  A
/// package that kites still swings by degrees; a real cast of this length
/// never holds one heading.
std::string stuckCompassNote(const LadcpCast& cast, const std::string& path) {
  constexpr std::size_t kMinEnsembles = 50;
  std::size_t n = 0;
  double first = NAN;
  for (double h : cast.heading) {
    if (!std::isfinite(h)) continue;
    if (n++ == 0) first = h;
    else if (h != first) return "";
  }
  if (n < kMinEnsembles) return "";
  return path + ": the compass heading is " + numberText(first) + " deg at every one of its " +
         std::to_string(n) + " ensembles: a stuck or disconnected compass";
}

/// Set bad the velocities of the ensembles tilted more than max_tilt_deg
/// (tilt = acos(cos pitch cos roll)); returns how many ensembles were.
std::size_t excludeTilted(double max_tilt_deg, LadcpCast* cast) {
  const double c = std::cos(max_tilt_deg * kDegToRad);
  std::size_t n = 0;
  for (std::size_t j = 0; j < cast->ensembles(); ++j) {
    const double p = cast->pitch[j] * kDegToRad, r = cast->roll[j] * kDegToRad;
    if (!std::isfinite(p) || !std::isfinite(r) || std::cos(p) * std::cos(r) >= c) continue;
    bool any = false;
    for (std::size_t b = 0; b < cast->bins(); ++b) {
      const std::size_t i = j * cast->bins() + b;
      any = any || std::isfinite(cast->u[i]);
      cast->u[i] = cast->v[i] = cast->w[i] = NAN;
    }
    n += any;
  }
  return n;
}

/// Screen as the instrument's WC threshold would: beam velocities of a
/// correlation below min_correlation (counts) set bad, said with their
/// count.  Ensembles recorded without the correlation data type (RDI's WD
/// command can leave it out) are not screened -- no correlation is no low
/// correlation -- and said.
void screenCorrelation(const std::string& path, int min_correlation, Pd0File* f,
                       std::vector<std::string>* warnings) {
  std::size_t screened = 0, total = 0, uncorrelated = 0;
  for (Pd0Ensemble& e : f->ensembles) {
    if (!e.has_velocity) continue;
    if (!e.has_correlation) {
      ++uncorrelated;
      continue;
    }
    for (std::size_t i = 0; i < e.velocity_mm_s.size(); ++i) {
      if (std::isnan(e.velocity_mm_s[i])) continue;
      ++total;
      if (e.correlation[i] < min_correlation) {
        e.velocity_mm_s[i] = NAN;
        ++screened;
      }
    }
  }
  if (screened)
    warnings->push_back(path + ": " + std::to_string(screened) + " of " + std::to_string(total) +
                        " beam velocities below correlation " +
                        std::to_string(min_correlation) + " set bad");
  if (uncorrelated)
    warnings->push_back(path + ": " + std::to_string(uncorrelated) + " of " +
                        std::to_string(f->ensembles.size()) +
                        " ensembles without a correlation data type (WD left it out): their "
                        "velocities not screened by correlation");
}

LadcpCast loadHead(const std::string& path, double lat, const RawStationOptions& opt,
                   std::vector<std::string>* warnings, std::uint32_t* serial_number) {
  Pd0File f = readPd0File(path);
  *serial_number = f.config.serial_number;
  screenCorrelation(path, opt.min_correlation, &f, warnings);
  for (const auto& w : f.report.warnings) warnings->push_back(w);
  if (f.report.checksum_failures)
    warnings->push_back(path + ": " + std::to_string(f.report.checksum_failures) +
                        " ensembles skipped (checksum)");
  if (f.report.impossible_attitude)
    warnings->push_back(path + ": " + std::to_string(f.report.impossible_attitude) +
                        " ensembles with impossible attitude set bad");
  Pd0CastOptions o;
  o.latitude_deg = std::isfinite(lat) ? lat : 45.0;
  LadcpCast cast = pd0ToLadcpCast(f, o, warnings);
  const std::size_t tilted = excludeTilted(opt.max_tilt_deg, &cast);
  if (tilted)
    warnings->push_back(path + ": " + std::to_string(tilted) + " ensembles tilted more than " +
                        numberText(opt.max_tilt_deg) + " deg: velocities set bad");
  return cast;
}

/// Refuse a head whose PD0 header says it looks the other way (heads
/// swapped in the config, or one head's file given for both).
void requireLooking(const LadcpCast& cast, const std::string& given_as, const std::string& path,
                    int station) {
  const bool want_down = given_as == "down";
  if (cast.looks_down == want_down) return;
  throw std::runtime_error("station " + std::to_string(station) + ": " + path + " is given as the " +
                           given_as + " head but its PD0 header says it looks " +
                           (cast.looks_down ? "down" : "up") +
                           " (system configuration, beam facing): heads swapped?");
}

}  // namespace

Navigation navigationFromCtd(const CtdCast& ctd, double max_gap_s) {
  Navigation nav;
  nav.source = ctd.source;
  nav.row_name = "scan";
  if (ctd.scan_lat.size() != ctd.scans() || ctd.scan_lon.size() != ctd.scans()) return nav;
  double last = -INFINITY;
  for (std::size_t i = 0; i < ctd.scans(); ++i) {
    const double t = ctd.time[i];
    if (!std::isfinite(t) || t <= last) continue;
    nav.fixes.push_back({t, ctd.scan_lat[i], ctd.scan_lon[i], i});
    last = t;
  }
  screenNavigation(&nav, max_gap_s);  // 0 N 0 E before the GPS is acquired, NaN, glitches
  return nav;
}

Navigation navigationFromCtdHeader(const CtdCast& ctd) {
  Navigation nav;
  nav.source = ctd.source + " (header position)";
  if (!std::isfinite(ctd.lat) || !std::isfinite(ctd.lon)) return nav;
  double t0 = INFINITY, t1 = -INFINITY;
  for (double t : ctd.time)
    if (std::isfinite(t)) {
      t0 = std::min(t0, t);
      t1 = std::max(t1, t);
    }
  if (!(t1 >= t0)) return nav;
  // one fix a minute over the record (and 10 min beyond it): positionAt
  // bridges no gap longer than the configured one
  for (double t = t0 - 600.0; t <= t1 + 660.0; t += 60.0) nav.fixes.push_back({t, ctd.lat, ctd.lon});
  return nav;
}

HeadStatistics headStatistics(const LadcpCast& c) {
  HeadStatistics s;
  s.head = c.head;
  bool bins[36] = {};
  double prev = NAN;
  for (double h : c.heading) {
    if (!std::isfinite(h)) continue;
    ++s.ensembles;
    bins[static_cast<int>(wrap360(h) / 10.0) % 36] = true;
    if (std::isfinite(prev)) {
      const double d = wrap180(h - prev);
      s.net_turns += d / 360.0;
      s.total_turns += std::fabs(d) / 360.0;
    }
    prev = h;
  }
  int n = 0;
  for (bool b : bins) n += b;
  s.coverage = n / 36.0;
  return s;
}

CompassComparison compareCompasses(const LadcpCast& down, const LadcpCast& up) {
  CompassComparison cc;
  std::vector<Complex> sum(36, Complex(0, 0));
  std::vector<int> cnt(36, 0);
  Complex all(0, 0);
  std::vector<std::pair<double, double>> pairs;  // (down heading, diff)
  std::size_t k = 0;
  for (std::size_t j = 0; j < down.ensembles(); ++j) {
    const double t = down.time[j];
    if (!std::isfinite(t) || !std::isfinite(down.heading[j])) continue;
    if (!pairInTime(up.time, t, &k) || !std::isfinite(up.heading[k])) continue;
    const double d = wrap180(up.heading[k] - down.heading[j]);
    const int b = static_cast<int>(wrap360(down.heading[j]) / 10.0) % 36;
    sum[b] += std::polar(1.0, d * kDegToRad);
    ++cnt[b];
    all += std::polar(1.0, d * kDegToRad);
    pairs.emplace_back(down.heading[j], d);
  }
  cc.mean_deg = std::abs(all) > 0 ? std::arg(all) * kRadToDeg : NAN;
  for (int b = 0; b < 36; ++b) {
    cc.bin_center_deg.push_back(10.0 * b + 5.0);
    cc.count.push_back(cnt[b]);
    cc.up_minus_down_deg.push_back(cnt[b] ? std::arg(sum[b]) * kRadToDeg : NAN);
  }
  // first harmonic of the bin means around the overall mean (bins weighted
  // equally, so that uneven sampling of headings does not bias it)
  double sa = 0, sb = 0;
  int nb = 0;
  for (int b = 0; b < 36; ++b) {
    if (!cnt[b]) continue;
    const double th = cc.bin_center_deg[b] * kDegToRad;
    const double dev = wrap180(cc.up_minus_down_deg[b] - cc.mean_deg);
    sa += dev * std::cos(th);
    sb += dev * std::sin(th);
    ++nb;
  }
  cc.harmonic_amp_deg = nb >= 8 ? 2.0 * std::hypot(sa, sb) / nb : NAN;
  return cc;
}

const std::vector<EnumName<LadcpHead>>& enumNames(LadcpHead) {
  static const std::vector<EnumName<LadcpHead>> t = {
      {LadcpHead::kDown, "down"}, {LadcpHead::kUp, "up"}, {LadcpHead::kBoth, "both"}};
  return t;
}

const std::vector<EnumName<UpCompass>>& enumNames(UpCompass) {
  static const std::vector<EnumName<UpCompass>> t = {{UpCompass::kOwn, "own"},
                                                     {UpCompass::kDown, "down"}};
  return t;
}

bool RawStationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!enumValid(head)) return fail("head must be " + enumChoices<LadcpHead>());
  if (!enumValid(up_compass)) return fail("up_compass must be " + enumChoices<UpCompass>());
  if (!enumValid(ctd_time)) return fail("ctd_time must be " + enumChoices<CnvTimeReference>());
  if (!(max_lag_s > 0 && std::isfinite(max_lag_s))) return fail("max_lag_s must be > 0");
  if (!lag_auto && !(std::fabs(lag_s) <= kMaxGivenLagS))
    return fail("lag_s must be within +-86400 s");
  if (!(max_depth_gap_s >= 0)) return fail("max_depth_gap_s must be >= 0");
  if (min_correlation < 0 || min_correlation > 255) return fail("min_correlation must be in [0, 255]");
  if (!(min_package_depth_m >= 0)) return fail("min_package_depth_m must be >= 0");
  if (!(max_tilt_deg > 0 && max_tilt_deg <= 90)) return fail("max_tilt_deg must be in (0, 90]");
  return true;
}

namespace {

/// Seconds a CTD's pressure may read one value before it is called stuck: a
/// live Sea-Bird sensor's last digit moves within seconds, even on deck.
constexpr double kStuckPressureS = 60.0;

/// The stretches where the CTD's pressure reads exactly one value for more
/// than kStuckPressureS while the package moved: the reading after the
/// stretch is more than kStuckJumpDbar away, or the record ends on it deeper
/// than kStuckEndDbar (a cast does not end at depth).  A package held still
/// (at the bottom, or the simulator's noise-free stop) has the same depth
/// before and after and is not called stuck.  Each note says "pressure
/// constant at P dbar for T s (scans a-b, then Q dbar) ...".
constexpr double kStuckJumpDbar = 10.0, kStuckEndDbar = 50.0;
struct StuckPressure {
  std::string note;
  std::size_t first = 0, last = 0;  ///< the stretch's scans
};
std::vector<StuckPressure> stuckPressureStretches(const CtdCast& ctd) {
  const auto& p = ctd.pressure_dbar;
  const std::size_t n = p.size();
  std::vector<StuckPressure> out;
  for (std::size_t a = 0, i = 1; a < n; a = i, i = a + 1) {
    while (i < n && std::isfinite(p[a]) && p[i] == p[a]) ++i;
    if (!std::isfinite(p[a]) || !(ctd.time[i - 1] - ctd.time[a] > kStuckPressureS)) continue;
    const bool moved = i < n ? std::isfinite(p[i]) && std::fabs(p[i] - p[a]) > kStuckJumpDbar
                             : p[a] > kStuckEndDbar;
    if (!moved) continue;
    out.push_back({ctd.source + ": pressure constant at " + numberText(p[a]) + " dbar for " +
                       numberText(std::round(ctd.time[i - 1] - ctd.time[a])) + " s (scans " +
                       std::to_string(a) + "-" + std::to_string(i - 1) + ", " +
                       (i < n ? "then " + numberText(p[i]) + " dbar"
                              : std::string("to the record's end")) +
                       "): a stuck sensor? Those scans set bad",
                   a, i - 1});
  }
  return out;
}

/// The CTD's package depth per scan (m; NaN where bad), and what a failed
/// lag search should say of a stuck pressure record ("; note: ..." per
/// stretch, "" where none: a likelier cause than the clocks).
struct CtdDepth {
  std::vector<double> depth;
  std::string stuck_hint;
};

/// The CTD cast and its depth per scan (UNESCO 1983 at the cast's latitude,
/// 45 deg without one), stuck stretches and spikes set bad; *lat: that
/// latitude.
CtdDepth loadCtd(const RawStationSpec& spec, const RawStationOptions& opt, RawStation* R,
                 double* lat) {
  R->ctd = readCtdCnv(spec.ctd, opt.ctd_time);
  requireCtdTimeSeries(R->ctd);
  R->ctd_lat = R->ctd.lat;
  R->ctd_lon = R->ctd.lon;
  *lat = std::isfinite(R->ctd.lat) ? R->ctd.lat : 45.0;
  if (!std::isfinite(R->ctd.lat))
    R->warnings.push_back(spec.ctd + ": no NMEA latitude in the header; depth computed at 45 deg");
  CtdDepth out;
  std::vector<double>& ctd_depth = out.depth;
  ctd_depth.resize(R->ctd.scans());
  for (std::size_t i = 0; i < R->ctd.scans(); ++i)
    ctd_depth[i] = std::isfinite(R->ctd.pressure_dbar[i])
                       ? depthFromPressureUnesco1983(R->ctd.pressure_dbar[i], *lat)
                       : NAN;
  for (const StuckPressure& stuck : stuckPressureStretches(R->ctd)) {
    R->warnings.push_back(stuck.note);
    out.stuck_hint += "; note: " + stuck.note;
    for (std::size_t i = stuck.first; i <= stuck.last; ++i) ctd_depth[i] = NAN;
  }
  const std::size_t spikes = removeDepthSpikes(R->ctd.time, &ctd_depth);
  if (spikes)
    R->warnings.push_back(spec.ctd + ": " + std::to_string(spikes) + " of " +
                          std::to_string(R->ctd.scans()) +
                          " scans with a pressure spike (depth off its 10-s median by more than "
                          "the package can move) set bad");
  return out;
}

/// Refer the up head to the down head's compass (as LDEO_IX can): its earth
/// velocities turn to the down heading at the same time plus the mean
/// mounting azimuth alpha_deg, and its heading becomes that down heading, so
/// one heading model C(theta_down), evaluated at the down compass's heading,
/// describes both heads' data.  Returns the up ensembles without a down one.
std::size_t referUpToDownCompass(const LadcpCast& down, double alpha_deg, LadcpCast* up) {
  LadcpCast& o = *up;
  std::size_t k = 0, unpaired = 0;
  for (std::size_t j = 0; j < o.ensembles(); ++j) {
    const double t = o.time[j];
    const bool paired = std::isfinite(t) && pairInTime(down.time, t, &k) &&
                        std::isfinite(down.heading[k]) && std::isfinite(o.heading[j]);
    if (!paired) {
      o.heading[j] = NAN;
      ++unpaired;
      continue;
    }
    const double h_new = wrap360(down.heading[k] + alpha_deg);
    const Complex turn = headingCorrectionFactor(wrap180(h_new - o.heading[j]));
    for (std::size_t b = 0; b < o.bins(); ++b) {
      const std::size_t i = j * o.bins() + b;
      const Complex w = Complex(o.u[i], o.v[i]) * turn;
      o.u[i] = w.real();
      o.v[i] = w.imag();
    }
    // the heading a correction C is a function of: the down compass's
    // measured heading (C is that compass's error), not h_new = it + alpha
    o.heading[j] = down.heading[k];
  }
  return unpaired;
}

/// The first and last of a record's finite times (lo > hi where none).
std::pair<double, double> timeSpan(const std::vector<double>& t) {
  double lo = INFINITY, hi = -INFINITY;
  for (double x : t)
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  return {lo, hi};
}

/// "first to last" of a record's finite times (UTC, ISO 8601), "no times"
/// where it has none.
std::string recordSpan(const std::vector<double>& t) {
  const auto [lo, hi] = timeSpan(t);
  return lo <= hi ? isoTime(lo) + " to " + isoTime(hi) : std::string("no times");
}

/// Where the other head's record overlaps the main head's for less than
/// half of the shorter record (a file of another cast or cruise, or a clock
/// set days off): "<other> records T0 to T1 and <main> T0 to T1: the heads'
/// records overlap X s of the shorter record's Y s (...)"; "" where they
/// share the cast.  Half:
/// the heads of one package ping from deck to deck, so their records
/// differ by the minutes one was started before the other, not by more
/// than half a cast.
std::string headsApartNote(const LadcpCast& main, const std::string& main_file,
                           const LadcpCast& other, const std::string& other_file) {
  const auto [a0, a1] = timeSpan(main.time);
  const auto [b0, b1] = timeSpan(other.time);
  const double shorter_s = std::min(a1 - a0, b1 - b0);
  const double overlap_s = std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
  if (!(a1 >= a0 && b1 >= b0) || overlap_s >= 0.5 * shorter_s) return "";
  return other_file + " records " + recordSpan(other.time) + " and " + main_file + " " +
         recordSpan(main.time) + ": the heads' records overlap " + numberText(std::round(overlap_s)) +
         " s of the shorter record's " + numberText(std::round(shorter_s)) +
         " s (less than half: not the same cast's heads?)";
}

/// The widest clock difference between the heads searched for (s): a
/// head set by hand from a watch, or started from another computer, is off
/// by seconds to a minute; a record further off is another cast's
/// (headsApartNote).
constexpr double kMaxHeadLagS = 300.0;

/// Heads triggered together (master and slave) stamp their ensembles within
/// hundredths of a second of each other when their clocks agree; the
/// vertical-velocity lag is good to a twentieth of an interval or so, which
/// a package turning 6 deg/s makes tenths of a degree of mounting azimuth.
/// Where, moved by lag_s, 90% of the other head's ensembles lie within a
/// tenth of an interval of the median offset to their nearest main
/// ensemble, the lag is refined by that median; else (heads pinging on
/// their own) it stays.  t_main in time order.
double snapToPings(const std::vector<double>& t_main, const std::vector<double>& t_other,
                   double lag_s, double interval_s) {
  std::vector<double> d;
  std::size_t k = 0;
  for (double t : t_other)
    if (std::isfinite(t) && pairInTime(t_main, t + lag_s, &k)) d.push_back(t_main[k] - (t + lag_s));
  if (d.size() < 30) return lag_s;
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::size_t close = 0;
  for (double x : d) close += std::fabs(x - median) <= 0.1 * interval_s;
  return close >= 0.9 * d.size() ? lag_s + median : lag_s;
}

/// The other head's clock against the main head's by their vertical
/// velocities (both see the package's winch and heave): where they differ
/// by more than an ensemble interval, the other head's times are moved to
/// the main head's clock, with a warning giving the lag (the compass
/// comparison pairs ensembles within 2 s: an up-head clock 5 s off turned
/// the mounting azimuth by 11 deg, 60 s by 130 deg).  Within an interval
/// nothing changes (a regular cruise's heads share a clock).
void alignHeadClocks(const LadcpCast& main, const std::string& main_file,
                     const std::string& other_file, LadcpCast* other, RawStation* R) {
  std::vector<double> t, w;  // the main head's ensembles in time order
  const std::vector<double> main_w = ladcpDescentRate(main);
  for (std::size_t j = 0; j < main.ensembles(); ++j)
    if (std::isfinite(main.time[j]) && (t.empty() || main.time[j] > t.back())) {
      t.push_back(main.time[j]);
      w.push_back(main_w[j]);
    }
  LagSearchOptions lo;
  lo.max_lag_s = kMaxHeadLagS;
  LagEstimate e;
  try {
    e = estimateHeadLag(t, w, other->time, ladcpDescentRate(*other), lo);
  } catch (const std::exception& x) {
    R->warnings.push_back(other_file + ": heads' clocks not compared with " + main_file + " (" +
                          x.what() + "): the mounting azimuth assumes one clock");
    return;
  }
  R->head_lag_s = e.lag_s;
  R->head_lag_correlation = e.correlation;
  const double interval_s = medianInterval(t);  // the main head's ensemble interval (t has >= 3)
  if (e.at_edge || !(e.correlation > 0.5)) {  // (said whatever the lag: it was not found)
    R->warnings.push_back(other_file + ": heads' clocks not compared with " + main_file +
                          " (best lag " + numberText(e.lag_s) + " s at correlation " +
                          numberText(e.correlation) + (e.at_edge ? ", at the search's edge" : "") +
                          ": not applied): the mounting azimuth assumes one clock and may be wrong");
    return;
  }
  if (!(std::fabs(e.lag_s) > interval_s)) return;  // within an ensemble: the pairing's 2 s holds
  R->head_lag_s = snapToPings(t, other->time, e.lag_s, interval_s);
  for (double& x : other->time) x += R->head_lag_s;
  R->head_lag_applied = true;
  R->warnings.push_back(other_file + ": heads' clocks differ: this head's clock is " +
                        numberText(std::fabs(R->head_lag_s)) + " s " +
                        (R->head_lag_s < 0 ? "ahead of " : "behind ") + main_file +
                        "'s (vertical-velocity correlation " + numberText(e.correlation) +
                        "); its times moved by " + numberText(R->head_lag_s) + " s");
}

/// The other head's file (if given): its statistics, the compass comparison
/// and, for head both, the second cast referred to the main compass.
void loadOtherHead(const RawStationSpec& spec, const RawStationOptions& opt, double lat,
                   std::uint32_t main_serial, RawStation* R) {
  const bool up = opt.head == LadcpHead::kUp;
  const std::string& main_file = up ? spec.up : spec.down;
  const std::string& other = up ? spec.down : spec.up;
  if (other.empty()) return;
  std::uint32_t other_serial = 0;
  LadcpCast o = loadHead(other, lat, opt, &R->warnings, &other_serial);
  requireLooking(o, up ? "down" : "up", other, spec.station);
  const std::string stuck = stuckCompassNote(o, other);
  if (!stuck.empty()) {
    // its velocities, its mounting azimuth and the compass comparison all
    // rest on that compass: the station goes on with the main head alone
    R->warnings.push_back(stuck + ": that head is left out (no compass comparison, no second head)");
    return;
  }
  if (main_serial != 0 && main_serial == other_serial)
    throw std::runtime_error("station " + std::to_string(spec.station) + ": " + main_file +
                             " and " + other + " come from the same instrument (serial " +
                             std::to_string(main_serial) +
                             " in both PD0 headers): give each head's own file");
  const std::string apart = headsApartNote(R->cast, main_file, o, other);
  if (!apart.empty()) {  // no ensemble pairs, or too few: as for a stuck compass
    R->warnings.push_back(apart + "; that head is left out (no compass comparison, no second head)");
    return;
  }
  alignHeadClocks(R->cast, main_file, other, &o, R);
  R->heads.push_back(headStatistics(o));
  R->has_comparison = true;
  R->comparison = up ? compareCompasses(o, R->cast) : compareCompasses(R->cast, o);
  R->pair_bins = up ? compassPairBins(o, R->cast) : compassPairBins(R->cast, o);
  if (opt.head != LadcpHead::kBoth) return;
  if (opt.up_compass == UpCompass::kOwn) {
    // the up head keeps its own compass: its own heading model
    R->second = std::move(o);
    R->has_second = true;
    return;
  }
  const std::size_t unpaired = referUpToDownCompass(R->cast, R->comparison.mean_deg, &o);
  if (unpaired)
    R->warnings.push_back(other + ": " + std::to_string(unpaired) +
                          " up ensembles without a down ensemble within 2 s: not used");
  R->second = std::move(o);
  R->has_second = true;
}

/// The CTD's depth rate against the LADCP's vertical velocity at the lag
/// (LagEstimate::rate_ratio): both see the package's motion, so their RMS
/// agree to a few percent (the LADCP's sound speed, the CTD's 3 s
/// smoothing of the heave, the ping noise; 0.996-1.000 on the simulated raw
/// cruises).  A pressure in another unit under the dbar name is a scale
/// the correlation does not see: psi x1.45, kPa x10, bar x0.1.  Outside
/// kDepthRateWarn a warning, outside kDepthRateSkip the station is skipped:
/// its depths would be wrong by that factor (docs/design.md §13).
constexpr double kDepthRateWarn[2] = {0.7, 1.4};
constexpr double kDepthRateSkip[2] = {0.5, 2.0};

void checkDepthRateScale(const RawStationSpec& spec, const LagEstimate& e, RawStation* R) {
  const double r = e.rate_ratio;
  if (!std::isfinite(r) || (r >= kDepthRateWarn[0] && r <= kDepthRateWarn[1])) return;
  char text[300];
  std::snprintf(text, sizeof text,
                ": CTD depth rate is %.3gx the LADCP's vertical velocity (RMS at the lag, "
                "%zu ensembles; %.1f-%.1f expected): pressure not in dbar?",
                r, e.overlap, kDepthRateWarn[0], kDepthRateWarn[1]);
  if (r < kDepthRateSkip[0] || r > kDepthRateSkip[1])
    throw std::runtime_error(spec.ctd + text + " The package depths would be wrong by that factor");
  R->warnings.push_back(spec.ctd + text);
}

/// The LADCP-CTD clock lag: by the package's vertical velocity, or as given.
void alignClocks(const RawStationSpec& spec, const RawStationOptions& opt,
                 const std::string& main_file, const CtdDepth& ctd, RawStation* R) {
  if (!opt.lag_auto) {
    R->lag_s = opt.lag_s;
    R->lag_correlation = NAN;
    return;
  }
  LagSearchOptions lo;
  lo.max_lag_s = opt.max_lag_s;
  LagEstimate e;
  try {
    e = estimateLadcpCtdLag(R->cast.time, ladcpDescentRate(R->cast), R->ctd.time, ctd.depth, lo);
  } catch (const std::exception& x) {
    throw std::runtime_error(spec.ctd + " and " + main_file +
                             ": cannot align the CTD and LADCP clocks: " + x.what() +
                             "; the LADCP records " + recordSpan(R->cast.time) + ", the CTD " +
                             recordSpan(R->ctd.time) + ctd.stuck_hint);
  }
  R->lag_s = e.lag_s;
  R->lag_correlation = e.correlation;
  if (e.at_edge)  // the true lag lies beyond the search: depths would be wrong
    throw std::runtime_error(spec.ctd + ": LADCP-CTD lag at the edge of the search (" +
                             numberText(e.lag_s) + " s, correlation " +
                             numberText(e.correlation) +
                             "): the clocks differ by more than inputs.ctd.max_lag_s; widen it "
                             "or give inputs.ctd.lag_s" + ctd.stuck_hint);
  if (!(e.correlation > 0.5) && !ctd.stuck_hint.empty())
    throw std::runtime_error(spec.ctd + ": LADCP-CTD lag " + numberText(e.lag_s) +
                             " s found at a weak correlation (" + numberText(e.correlation) +
                             ") beside a stuck pressure record" + ctd.stuck_hint +
                             "; give inputs.ctd.lag_s if the clocks are known");
  if (!(e.correlation > 0.5))
    R->warnings.push_back(spec.ctd + ": weak LADCP-CTD vertical-velocity correlation " +
                          numberText(e.correlation));
  checkDepthRateScale(spec, e, R);
}

/// The ensembles the CTD gives no depth (before the shallow ones are set
/// aside): those without a time (an invalid real-time clock), those outside
/// the CTD record, and those inside it, in a gap of its depths longer than
/// max_depth_gap_s (bad_flag scans, a dropped stretch).
struct DepthlessEnsembles {
  std::size_t no_clock = 0, outside = 0, in_gap = 0;
};

DepthlessEnsembles depthless(const std::vector<double>& ladcp_time,
                             const std::vector<double>& ctd_time,
                             const std::vector<double>& depth, double lag_s) {
  DepthlessEnsembles n;
  for (std::size_t j = 0; j < depth.size(); ++j) {
    if (std::isfinite(depth[j])) continue;
    const double t = ladcp_time[j] + lag_s;
    if (!std::isfinite(t)) {
      ++n.no_clock;
      continue;
    }
    const bool inside = !ctd_time.empty() && t >= ctd_time.front() && t <= ctd_time.back();
    ++(inside ? n.in_gap : n.outside);
  }
  return n;
}

/// Each ensemble's package depth from the CTD at the lag; none for the
/// package at or above the surface (on deck, in the splash zone).
void packageDepths(const RawStationSpec& spec, const RawStationOptions& opt,
                   const std::string& main_file, const std::vector<double>& ctd_depth,
                   RawStation* R) {
  R->cast.depth = packageDepthAtEnsembles(R->cast.time, R->ctd.time, ctd_depth, R->lag_s,
                                          opt.max_depth_gap_s);
  if (R->has_second) {
    R->second.depth = packageDepthAtEnsembles(R->second.time, R->ctd.time, ctd_depth, R->lag_s,
                                              opt.max_depth_gap_s);
    for (double& z : R->second.depth)
      if (std::isfinite(z) && z < opt.min_package_depth_m) z = NAN;
  }
  // (counted before the shallow ones are set aside: an ensemble is said in
  // one warning, not in both)
  const DepthlessEnsembles none =
      depthless(R->cast.time, R->ctd.time, R->cast.depth, R->lag_s);
  const std::size_t with_depth = R->cast.ensembles() - none.no_clock - none.outside - none.in_gap;
  std::size_t shallow = 0;
  for (double& z : R->cast.depth)
    if (std::isfinite(z) && z < opt.min_package_depth_m) {
      z = NAN;
      ++shallow;
    }
  if (shallow)
    R->warnings.push_back(main_file + ": " + std::to_string(shallow) +
                          " ensembles shallower than " + numberText(opt.min_package_depth_m) +
                          " m excluded");
  if (with_depth == 0)
    throw std::runtime_error(spec.ctd + ": the CTD record does not overlap the LADCP cast " +
                             main_file);
  if (with_depth == shallow)
    throw std::runtime_error(main_file + ": every ensemble the CTD record gives a depth is "
                             "shallower than " + numberText(opt.min_package_depth_m) +
                             " m (the package never went in the water?)");
  if (none.no_clock)
    R->warnings.push_back(main_file + ": " + std::to_string(none.no_clock) +
                          " ensembles without a valid clock (the real-time clock not a date): "
                          "no depth");
  if (none.outside)
    R->warnings.push_back(main_file + ": " + std::to_string(none.outside) +
                          " ensembles outside the CTD record (no depth)");
  if (none.in_gap)
    R->warnings.push_back(main_file + ": " + std::to_string(none.in_gap) +
                          " ensembles in gaps of the CTD record's depths longer than " +
                          numberText(opt.max_depth_gap_s) +
                          " s (bad_flag or missing scans): no depth");
}

/// Where the CTD's scan times come from the ship's GPS, what says so (the
/// timeQ column, the "* NMEA UTC (Time)" reference, a "# start_time" noted
/// "[NMEA time, ...]"); "" where they do not (a PC's or the instrument's
/// clock, no better known than the LADCP's).
std::string ctdNmeaUtcBasis(const CtdCast& c) {
  if (c.scan_time_column == "timeQ") return "the timeQ column (NMEA seconds)";
  if (c.scan_time_column != "timeS" && c.scan_time_column != "timeJ") return "";
  if (c.start_time_source == "NMEA UTC") return c.scan_time_column + " from '* NMEA UTC (Time)'";
  if (c.start_time_source == "start_time" && c.start_time_note.find("NMEA") != std::string::npos)
    return c.scan_time_column + " from '# start_time' [" + c.start_time_note + "]";
  return "";
}

/// A LADCP-CTD lag beyond kMaxUtcLagS is no drift of two clocks set alike
/// but one clock set to another time (local time, a wrong time zone).  Where
/// the CTD's times are NMEA UTC, the LADCP's is the one off: its ensembles
/// (both heads) move onto the CTD's clock, the SADCP's and the
/// navigation's, after the depths are taken at the lag (docs/design.md §13).
/// Otherwise which clock is off is unknown: said, nothing moved.
void noteClockOffUtc(const std::string& main_file, RawStation* R) {
  if (!(std::fabs(R->lag_s) > kMaxUtcLagS)) return;
  const std::string basis = ctdNmeaUtcBasis(R->ctd);
  const std::string lag = "LADCP-CTD lag " + numberText(R->lag_s) + " s (t_ctd = t_ladcp + lag) "
                          "beyond +-" + numberText(kMaxUtcLagS) + " s";
  if (basis.empty()) {
    R->warnings.push_back(main_file + ": " + lag + ", and the CTD's times are not NMEA UTC (" +
                          (R->ctd.start_time_source.empty() ? std::string("no reference time")
                                                            : R->ctd.start_time_source) +
                          "): one of the two clocks is off UTC by about " +
                          numberText(std::fabs(R->lag_s)) +
                          " s, which one is not known; the SADCP and navigation are matched on "
                          "the LADCP's clock (check both)");
    return;
  }
  for (double& t : R->cast.time) t += R->lag_s;
  if (R->has_second)
    for (double& t : R->second.time) t += R->lag_s;
  R->warnings.push_back(main_file + ": " + lag + " while the CTD's times are NMEA UTC (" + basis +
                        "): the LADCP's clock is off UTC by " + numberText(std::fabs(R->lag_s)) +
                        " s (" + (R->lag_s < 0 ? "ahead" : "behind") +
                        ": set to local time?); its ensembles are matched to the SADCP and "
                        "navigation on the CTD's clock (moved by " + numberText(R->lag_s) + " s)");
}

/// Every file of the station that is given but absent, named at once (a
/// pattern's station whose PD0 and CNV are both missing said only the CNV);
/// a path that cannot be resolved (a symbolic link loop, a folder without
/// permission) is said as such, with the system's reason, not as missing.
void requireFilesPresent(const RawStationSpec& spec) {
  std::string missing, unresolved;
  for (const std::string* f : {&spec.down, &spec.up, &spec.ctd}) {
    std::error_code ec;
    if (f->empty() || std::filesystem::exists(*f, ec)) continue;
    if (ec) {
      unresolved += (unresolved.empty() ? "" : ", ") + *f + " (" + ec.message() + ")";
      continue;
    }
    std::error_code link_ec;
    const bool dangling = std::filesystem::is_symlink(*f, link_ec);
    missing += (missing.empty() ? "" : ", ") + *f + (dangling ? " (a symbolic link to nothing)" : "");
  }
  const std::string station = "station " + std::to_string(spec.station) + ": ";
  if (!unresolved.empty())
    throw std::runtime_error(station + "cannot resolve the path of " + unresolved +
                             (missing.empty() ? "" : "; missing file(s): " + missing));
  if (!missing.empty()) throw std::runtime_error(station + "missing file(s): " + missing);
}

}  // namespace

RawStation loadRawStation(const RawStationSpec& spec, const RawStationOptions& opt) {
  RawStation R;
  loadRawStation(spec, opt, &R);
  return R;
}

void loadRawStation(const RawStationSpec& spec, const RawStationOptions& opt, RawStation* out) {
  RawStation& R = *out;
  R.station = spec.station;
  std::string invalid;
  if (!opt.IsValid(&invalid)) throw std::invalid_argument("RawStationOptions: " + invalid);
  const bool both = opt.head == LadcpHead::kBoth;
  const bool up = opt.head == LadcpHead::kUp;
  if (both && (spec.down.empty() || spec.up.empty()))
    throw std::runtime_error("station " + std::to_string(spec.station) +
                             ": head both needs the down and the up PD0 file");
  const std::string& main_file = up ? spec.up : spec.down;
  if (main_file.empty())
    throw std::runtime_error("station " + std::to_string(spec.station) + ": no " +
                             enumName(opt.head) + "-looking PD0 file given");
  requireFilesPresent(spec);
  // CTD first: its position serves the pressure -> depth conversion
  double lat = 45.0;
  const CtdDepth ctd = loadCtd(spec, opt, &R, &lat);
  std::uint32_t main_serial = 0;
  R.cast = loadHead(main_file, lat, opt, &R.warnings, &main_serial);
  requireLooking(R.cast, up ? "up" : "down", main_file, spec.station);
  const std::string stuck = stuckCompassNote(R.cast, main_file);
  if (!stuck.empty())
    throw std::runtime_error(stuck + ", whose velocities cannot be referred to north");
  R.heads.push_back(headStatistics(R.cast));
  loadOtherHead(spec, opt, lat, main_serial, &R);
  alignClocks(spec, opt, main_file, ctd, &R);
  packageDepths(spec, opt, main_file, ctd.depth, &R);
  noteClockOffUtc(main_file, &R);
}

}  // namespace compasscal
