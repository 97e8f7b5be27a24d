// compasscal: the sign conventions, written once (docs/design.md §1).
//
//  * Heading theta: degrees clockwise from (magnetic) north, as the compass
//    reports it; any real number is accepted, wrap360() maps it to [0, 360).
//  * Correction C = theta_actual - theta_measured, degrees.  C > 0: the package
//    really points clockwise of what the compass says.
//  * Velocity: u east, v north, m/s inside the code (cm/s only in reports).
//    As a complex number w = u + i v.
//  * A heading that is wrong by C rotates every earth-referenced horizontal
//    vector computed with it:   w_true = w_measured * exp(-i C)
//    (a clockwise rotation by C).  The simulator derives this from physics and
//    tests/test_end_to_end.cpp confirms it.
//  * Declination D (degrees, east positive) turns magnetic into true bearings:
//    bearing_true = bearing_magnetic + D, so w_true_north = w_magnetic * exp(-i D).
//  * Time: UTC, double seconds since 1970-01-01T00:00:00Z.
#pragma once

#include <complex>
#include <string>

namespace compasscal {

/// Complex horizontal velocity u + i v (m/s, u east, v north).
using Complex = std::complex<double>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kSecondsPerDay = 86400.0;
/// The largest station number (a config's, an output table's): station
/// numbers are int.
constexpr double kMaxStationNumber = 999999999;

/// Map an angle in degrees to [0, 360).
double wrap360(double deg);
/// Map an angle in degrees to [-180, 180).
double wrap180(double deg);

/// Apply a heading correction C (degrees) to an earth-referenced vector that
/// was computed with the measured heading: returns w * exp(-i C).
Complex applyHeadingCorrection(Complex w_measured, double correction_deg);
/// The factor exp(-i C) itself, for many vectors of one ensemble:
/// applyHeadingCorrection(w, C) == w * headingCorrectionFactor(C) exactly.
Complex headingCorrectionFactor(double correction_deg);

/// The inverse: what a compass wrong by C (degrees) makes of a true vector,
/// w_true * exp(+i C).
Complex applyHeadingError(Complex w_true, double correction_deg);

/// Turn a vector referenced to magnetic north into one referenced to true
/// north, given declination D in degrees (east positive): w * exp(-i D).
Complex magneticToTrue(Complex w_magnetic, double declination_deg);

/// Compass bearing (degrees clockwise from north, [0, 360)) of a vector.
double bearingDeg(Complex w);
/// Unit vector u + i v pointing along a compass bearing (degrees).
Complex unitAlongBearing(double bearing_deg);

/// Seconds since 1970-01-01 UTC of a civil UTC date and time.
/// year 1900..2200, month 1..12, day 1..31, hour/min 0.., sec [0, 60].
double utcSeconds(int year, int month, int day, int hour = 0, int minute = 0,
                  double second = 0.0);
/// The calendar these functions cover: the years 0000 to 9999, i.e.
/// t (seconds since 1970) in [kCalendarStartS, kCalendarEndS).
constexpr double kCalendarStartS = -62167219200.0;  ///< 0000-01-01T00:00:00Z
constexpr double kCalendarEndS = 253402300800.0;    ///< 10000-01-01T00:00:00Z
/// t is finite and within the calendar.
bool inCalendar(double t);
/// A plausible time of an oceanographic measurement: between 1900-01-01 and
/// 2200-01-01.  Readers refuse data times outside it (a time in the wrong
/// unit or origin, a corrupt value) naming the file and record.
bool isPlausibleMeasurementTime(double t);
/// "is at <isoTime(t)>, not a measurement time (1900 to 2200: wrong units or
/// origin?)", for readers' messages about a time that is not plausible.
std::string implausibleTimeText(double t);
/// The civil UTC date of t (seconds since 1970); any fields may be nullptr.
/// Throws std::out_of_range when t is not inCalendar().
void utcCivil(double t, int* year, int* month, int* day, int* hour,
              int* minute, double* second);
/// ISO 8601 text "YYYY-MM-DDThh:mm:ssZ" of t (seconds since 1970).  A t
/// outside the calendar (or NaN) gives "(1e+300 s since 1970: not a time in
/// the years 0000-9999)": defined for every double, so that a message can
/// show whatever a file held.
std::string isoTime(double t);
/// Parse "YYYY-MM-DD[Thh:mm[:ss[.fff]]][Z]" (also with a space for T).
/// Throws std::invalid_argument naming the text when it is not such a time.
double parseIsoTime(const std::string& text);
/// Decimal year of t (for magnetic models), e.g. 1997.83.
double decimalYear(double t);

/// A number as messages show it: printf's %g, six significant digits
/// without trailing zeros ("60", "1.5", "0.0256574", "nan").
std::string numberText(double x);

}  // namespace compasscal
