#include "compasscal/core/conventions.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "compasscal/core/printable_text.h"

namespace compasscal {

double wrap360(double deg) {
  double r = std::fmod(deg, 360.0);
  if (r < 0) r += 360.0;
  if (r >= 360.0) r -= 360.0;
  return r;
}

double wrap180(double deg) {
  double r = wrap360(deg + 180.0) - 180.0;
  return r;
}

Complex headingCorrectionFactor(double correction_deg) {
  return std::polar(1.0, -correction_deg * kDegToRad);
}

Complex applyHeadingCorrection(Complex w_measured, double correction_deg) {
  return w_measured * headingCorrectionFactor(correction_deg);
}

Complex applyHeadingError(Complex w_true, double correction_deg) {
  return w_true * std::polar(1.0, correction_deg * kDegToRad);
}

Complex magneticToTrue(Complex w_magnetic, double declination_deg) {
  return w_magnetic * std::polar(1.0, -declination_deg * kDegToRad);
}

double bearingDeg(Complex w) {
  return wrap360(std::atan2(w.real(), w.imag()) * kRadToDeg);
}

Complex unitAlongBearing(double bearing_deg) {
  const double b = bearing_deg * kDegToRad;
  return {std::sin(b), std::cos(b)};
}

namespace {
// Days from 1970-01-01 to a civil date (proleptic Gregorian; H. Hinnant's
// well-known algorithm, written from its description).
long daysFromCivil(long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long>(doe) - 719468;
}
void civilFromDays(long z, long* y, unsigned* m, unsigned* d) {
  z += 719468;
  const long era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const long yy = static_cast<long>(yoe) + era * 400;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  *d = doy - (153 * mp + 2) / 5 + 1;
  *m = mp < 10 ? mp + 3 : mp - 9;
  *y = yy + (*m <= 2);
}
}  // namespace

double utcSeconds(int year, int month, int day, int hour, int minute,
                  double second) {
  return static_cast<double>(daysFromCivil(year, month, day)) * kSecondsPerDay +
         hour * 3600.0 + minute * 60.0 + second;
}

bool inCalendar(double t) { return t >= kCalendarStartS && t < kCalendarEndS; }

bool isPlausibleMeasurementTime(double t) {
  static const double first = utcSeconds(1900, 1, 1), end = utcSeconds(2200, 1, 1);
  return t >= first && t < end;
}

std::string implausibleTimeText(double t) {
  return "is at " + isoTime(t) + ", not a measurement time (1900 to 2200: wrong units or origin?)";
}

namespace {
std::string outsideCalendar(double t) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "(%.6g s since 1970: not a time in the years 0000-9999)", t);
  return buf;
}
}  // namespace

void utcCivil(double t, int* year, int* month, int* day, int* hour,
              int* minute, double* second) {
  if (!inCalendar(t)) throw std::out_of_range("utcCivil: " + outsideCalendar(t));
  const double days = std::floor(t / kSecondsPerDay);
  double rem = t - days * kSecondsPerDay;
  long y;
  unsigned m, d;
  civilFromDays(static_cast<long>(days), &y, &m, &d);
  const int h = static_cast<int>(rem / 3600.0);
  rem -= h * 3600.0;
  const int mi = static_cast<int>(rem / 60.0);
  rem -= mi * 60.0;
  if (year) *year = static_cast<int>(y);
  if (month) *month = static_cast<int>(m);
  if (day) *day = static_cast<int>(d);
  if (hour) *hour = h;
  if (minute) *minute = mi;
  if (second) *second = rem;
}

std::string isoTime(double t) {
  const double rounded = std::round(t);
  if (!inCalendar(rounded)) return outsideCalendar(t);
  int y, mo, d, h, mi;
  double s;
  utcCivil(rounded, &y, &mo, &d, &h, &mi, &s);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02dZ", y, mo, d, h,
                mi, static_cast<int>(std::lround(s)));
  return buf;
}

double parseIsoTime(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double s = 0;
  char sep = 0;
  int n = std::sscanf(text.c_str(), "%4d-%2d-%2d%c%2d:%2d:%lf", &y, &mo, &d,
                      &sep, &h, &mi, &s);
  const bool ok = (n == 3) || (n >= 6 && (sep == 'T' || sep == ' '));
  if (!ok || mo < 1 || mo > 12 || d < 1 || d > 31 || h < 0 || h > 23 ||
      mi < 0 || mi > 59 || s < 0 || s > 60) {
    throw std::invalid_argument("not an ISO 8601 UTC time: " + quotedText(text, 60));
  }
  return utcSeconds(y, mo, d, h, mi, s);
}

double decimalYear(double t) {
  int y;
  utcCivil(t, &y, nullptr, nullptr, nullptr, nullptr, nullptr);
  const double t0 = utcSeconds(y, 1, 1);
  const double t1 = utcSeconds(y + 1, 1, 1);
  return y + (t - t0) / (t1 - t0);
}

std::string numberText(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

}  // namespace compasscal
