// compasscal: Sea-Bird .cnv writer (see include/compasscal/cnv_writer.h).
#include "compasscal/io/cnv_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/pressure_depth.h"

namespace compasscal {

namespace {

void fail(const std::string& what) { throw std::invalid_argument("CNV writer: " + what); }

/// Sea-Bird header time "Jan 13 2015 06:07:54" of whole seconds t.
std::string seabirdTime(double t) {
  static const char* kMonths[12] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                    "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
  int y, mo, d, h, mi;
  double s;
  utcCivil(t, &y, &mo, &d, &h, &mi, &s);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%s %02d %04d %02d:%02d:%02d", kMonths[mo - 1], d, y, h, mi,
                static_cast<int>(std::lround(s)));
  return buf;
}

/// NMEA header position "26 59.67 N" (lat) or "079 36.96 W" (lon).
std::string nmeaPosition(double deg, bool is_lat) {
  const char hemi = is_lat ? (deg < 0 ? 'S' : 'N') : (deg < 0 ? 'W' : 'E');
  const double a = std::fabs(deg);
  long whole = static_cast<long>(std::floor(a));
  double minutes = std::round((a - whole) * 60.0 * 100.0) / 100.0;
  if (minutes >= 60.0) {
    minutes -= 60.0;
    ++whole;
  }
  char buf[32];
  if (is_lat) std::snprintf(buf, sizeof buf, "%02ld %05.2f %c", whole, minutes, hemi);
  else std::snprintf(buf, sizeof buf, "%03ld %05.2f %c", whole, minutes, hemi);
  return buf;
}

double standardTemperature(double z) { return 2.0 + 18.0 * std::exp(-std::max(0.0, z) / 500.0); }

}  // namespace

double pressureFromDepthUnesco1983(double depth_m, double lat_deg) {
  if (!std::isfinite(lat_deg) || lat_deg < -90 || lat_deg > 90)
    fail("latitude " + std::to_string(lat_deg) + " deg outside [-90, 90]");
  if (std::isnan(depth_m)) return depth_m;
  if (!(depth_m >= -10 && depth_m <= 11000))
    fail("depth " + std::to_string(depth_m) + " m outside -10..11000 m");
  // z(p) is smooth and increasing (dz/dp ~ 0.99 m/dbar): Newton from p = z
  // with a numerical derivative converges in a few steps.
  double p = depth_m * 1.01;
  for (int it = 0; it < 50; ++it) {
    const double z = depthFromPressureUnesco1983(p, lat_deg);
    const double h = 1e-3;
    const double dzdp = (depthFromPressureUnesco1983(p + h, lat_deg) -
                         depthFromPressureUnesco1983(p - h, lat_deg)) / (2 * h);
    const double step = (z - depth_m) / dzdp;
    p -= step;
    if (std::fabs(step) < 1e-9) break;
  }
  return p;
}

CtdTimeSeries ctdSeriesFromCast(const LadcpCast& cast, double lat_deg, double lon_deg,
                                double interval_s, double clock_offset_s) {
  const std::size_t n = cast.ensembles();
  if (n < 2 || cast.depth.size() != n) fail("the cast needs >= 2 ensembles with depths");
  if (!(interval_s > 0)) fail("interval must be > 0 s");
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(cast.time[j]) || !std::isfinite(cast.depth[j]))
      fail("ensemble " + std::to_string(j) + ": time or depth not finite");
    if (j > 0 && !(cast.time[j] > cast.time[j - 1]))
      fail("ensemble times are not increasing at " + std::to_string(j));
  }
  CtdTimeSeries s;
  s.lat_deg = lat_deg;
  s.lon_deg = lon_deg;
  s.interval_s = interval_s;
  // the record covers the cast with kCtdMarginS to spare at each end, as a
  // CTD switched on before the LADCP's first ensemble and off after its
  // last (the depth held at the end ensembles'): a LADCP - CTD lag found
  // within that leaves no ensemble without a depth
  const double t0 = cast.time.front() - kCtdMarginS, t1 = cast.time.back() + kCtdMarginS;
  std::size_t k = 0;
  for (long i = 0;; ++i) {
    const double t = t0 + i * interval_s;
    if (t > t1 + 1e-9) break;
    while (k + 2 < n && cast.time[k + 1] < t) ++k;
    const double f = std::clamp((t - cast.time[k]) / (cast.time[k + 1] - cast.time[k]), 0.0, 1.0);
    s.time.push_back(t + clock_offset_s);
    s.depth_m.push_back(cast.depth[k] + f * (cast.depth[k + 1] - cast.depth[k]));
  }
  return s;
}

void writeCtdCnv(const CtdTimeSeries& s, const std::string& path) {
  const std::size_t n = s.time.size();
  if (n == 0 || s.depth_m.size() != n) fail(path + ": time and depth must be non-empty and equally long");
  if (!s.temperature_c.empty() && s.temperature_c.size() != n) fail(path + ": temperature length");
  if (!s.salinity_psu.empty() && s.salinity_psu.size() != n) fail(path + ": salinity length");
  if (!(s.interval_s > 0)) fail(path + ": interval must be > 0 s");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.time[i]) || !std::isfinite(s.depth_m[i]))
      fail(path + ": scan " + std::to_string(i) + ": time or depth not finite");
    if (i > 0 && !(s.time[i] > s.time[i - 1]))
      fail(path + ": scan " + std::to_string(i) + ": times are not increasing");
  }
  const double start = std::floor(s.time.front());
  std::vector<double> p(n), t(n), sal(n), el(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = pressureFromDepthUnesco1983(s.depth_m[i], s.lat_deg);
    t[i] = s.temperature_c.empty() ? standardTemperature(s.depth_m[i]) : s.temperature_c[i];
    sal[i] = s.salinity_psu.empty() ? 35.0 : s.salinity_psu[i];
    el[i] = s.time[i] - start;
  }
  auto span = [&](const std::vector<double>& v, const char* fmt) {
    const auto mm = std::minmax_element(v.begin(), v.end());
    char buf[80];
    std::snprintf(buf, sizeof buf, fmt, *mm.first, *mm.second);
    return std::string(buf);
  };
  std::vector<double> depth(s.depth_m);
  const char* eol = "\r\n";
  AtomicTextFile f(path);
  auto& o = f.out();
  const std::string when = seabirdTime(start);
  o << "* Sea-Bird SBE 9 Data File:" << eol
    << "* FileName = " << std::filesystem::path(path).stem().string() << ".hex" << eol
    << "* Software Version Seasave V 7.21 (compasscal simulator)" << eol
    << "* Temperature SN = 0000" << eol
    << "* Conductivity SN = 0000" << eol
    << "* Number of Bytes Per Scan = 37" << eol
    << "* Number of Voltage Words = 4" << eol
    << "* Number of Scans Averaged by the Deck Unit = 1" << eol
    << "* System UpLoad Time = " << when << eol
    << "* NMEA Latitude = " << nmeaPosition(s.lat_deg, true) << eol
    << "* NMEA Longitude = " << nmeaPosition(s.lon_deg, false) << eol
    << "* NMEA UTC (Time) = " << when << eol
    << "* Store Lat/Lon Data = Append to Every Scan" << eol
    << "** Ship: " << s.ship << eol;
  if (!s.station.empty()) o << "** Station: " << s.station << eol;
  o << "** Simulated data: compasscal simulate (not a real instrument record)" << eol
    << "* System UTC = " << when << eol
    << "# nquan = 6" << eol
    << "# nvalues = " << n << eol
    << "# units = specified" << eol
    << "# name 0 = timeS: Time, Elapsed [seconds]" << eol
    << "# name 1 = prDM: Pressure, Digiquartz [db]" << eol
    << "# name 2 = depSM: Depth [salt water, m]" << eol
    << "# name 3 = t090C: Temperature [ITS-90, deg C]" << eol
    << "# name 4 = sal00: Salinity, Practical [PSU]" << eol
    << "# name 5 = flag:  0.000e+00" << eol
    << "# span 0 = " << span(el, "%11.3f, %11.3f") << eol
    << "# span 1 = " << span(p, "%11.3f, %11.3f") << eol
    << "# span 2 = " << span(depth, "%11.3f, %11.3f") << eol
    << "# span 3 = " << span(t, "%11.4f, %11.4f") << eol
    << "# span 4 = " << span(sal, "%11.4f, %11.4f") << eol
    << "# span 5 = 0.0000e+00, 0.0000e+00" << eol;
  char buf[160];
  std::snprintf(buf, sizeof buf, "# interval = seconds: %g", s.interval_s);
  o << buf << eol
    << "# start_time = " << when << " [System UTC, header]" << eol
    << "# bad_flag = -9.990e-29" << eol
    << "# datcnv_date = " << seabirdTime(start) << ", 7.21d [compasscal]" << eol
    << "# file_type = ascii" << eol
    << "*END*" << eol;
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%11.3f %10.3f %10.3f %10.4f %10.4f %11.4e", el[i], p[i],
                  depth[i], t[i], sal[i], 0.0);
    o << buf << eol;
  }
  f.commit();
}

}  // namespace compasscal
