#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/core/geodesy.h"

using namespace compasscal;

TEST(Conventions, WrapAngles) {
  EXPECT_DOUBLE_EQ(wrap360(-10), 350);
  EXPECT_DOUBLE_EQ(wrap360(720.5), 0.5);
  EXPECT_DOUBLE_EQ(wrap180(190), -170);
  EXPECT_DOUBLE_EQ(wrap180(-180), -180);
}

TEST(Conventions, BearingsAndUnitVectors) {
  EXPECT_NEAR(bearingDeg(Complex(1, 0)), 90, 1e-12);   // east
  EXPECT_NEAR(bearingDeg(Complex(0, 1)), 0, 1e-12);    // north
  EXPECT_NEAR(bearingDeg(Complex(0, -1)), 180, 1e-12); // south
  EXPECT_NEAR(bearingDeg(unitAlongBearing(123.0)), 123.0, 1e-12);
}

// A correction C > 0 means the package really points clockwise of what the
// compass says, so a vector computed with the measured heading must be turned
// clockwise by C: its bearing grows by C.
TEST(Conventions, CorrectionTurnsClockwise) {
  const Complex w_meas = 0.7 * unitAlongBearing(40.0);
  const Complex w_true = applyHeadingCorrection(w_meas, 15.0);
  EXPECT_NEAR(bearingDeg(w_true), 55.0, 1e-12);
  EXPECT_NEAR(std::abs(w_true), 0.7, 1e-15);
  EXPECT_NEAR(std::abs(applyHeadingError(w_true, 15.0) - w_meas), 0, 1e-15);
  // declination: a magnetic bearing of 10 deg with D = -7 deg is true 3 deg
  EXPECT_NEAR(bearingDeg(magneticToTrue(unitAlongBearing(10.0), -7.0)), 3.0, 1e-12);
}

TEST(Conventions, TimeRoundTrip) {
  EXPECT_DOUBLE_EQ(utcSeconds(1970, 1, 1), 0.0);
  EXPECT_DOUBLE_EQ(utcSeconds(2000, 3, 1), 951868800.0);  // date -u -d 2000-03-01 +%s
  EXPECT_DOUBLE_EQ(parseIsoTime("2015-01-13T06:07:00Z"), 1421129220.0);
  EXPECT_EQ(isoTime(1421129220.0), "2015-01-13T06:07:00Z");
  EXPECT_DOUBLE_EQ(parseIsoTime("2017-01-01 00:00:00"), 1483228800.0);
  EXPECT_THROW(parseIsoTime("yesterday"), std::invalid_argument);
  EXPECT_NEAR(decimalYear(utcSeconds(1997, 7, 2, 12)), 1997.5, 1e-3);
}

// Issue 12: isoTime of a time beyond the calendar (from a corrupt file) was
// undefined behaviour (a double out of range converted to long); now it is
// an explicit text, and utcCivil refuses.
TEST(Conventions, TimesBeyondTheCalendarHaveAnExplicitText) {
  EXPECT_DOUBLE_EQ(kCalendarStartS, utcSeconds(0, 1, 1));
  EXPECT_DOUBLE_EQ(kCalendarEndS, utcSeconds(10000, 1, 1));
  EXPECT_EQ(isoTime(kCalendarStartS), "0000-01-01T00:00:00Z");
  EXPECT_EQ(isoTime(kCalendarEndS - 1), "9999-12-31T23:59:59Z");
  EXPECT_EQ(isoTime(1e300), "(1e+300 s since 1970: not a time in the years 0000-9999)");
  EXPECT_EQ(isoTime(-1e300), "(-1e+300 s since 1970: not a time in the years 0000-9999)");
  EXPECT_EQ(isoTime(std::nan("")), "(nan s since 1970: not a time in the years 0000-9999)");
  EXPECT_EQ(isoTime(INFINITY), "(inf s since 1970: not a time in the years 0000-9999)");
  EXPECT_EQ(isoTime(kCalendarEndS), "(2.53402e+11 s since 1970: not a time in the years 0000-9999)");
  EXPECT_THROW(utcCivil(1e300, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
               std::out_of_range);
  EXPECT_THROW(decimalYear(std::nan("")), std::out_of_range);
  EXPECT_TRUE(isPlausibleMeasurementTime(utcSeconds(1900, 1, 1)));
  EXPECT_TRUE(isPlausibleMeasurementTime(parseIsoTime("2015-01-13T06:07:00Z")));
  EXPECT_FALSE(isPlausibleMeasurementTime(utcSeconds(1900, 1, 1) - 1));
  EXPECT_FALSE(isPlausibleMeasurementTime(utcSeconds(2200, 1, 1)));
  EXPECT_FALSE(isPlausibleMeasurementTime(std::nan("")));
}

// Positions as a log writes them: hemispheres by letter, longitude wrapped.
TEST(Conventions, PositionText) {
  EXPECT_EQ(positionText(27.0, -79.6), "27.00000 N 79.60000 W");
  EXPECT_EQ(positionText(-33.123456, 151.2), "33.12346 S 151.20000 E");
  EXPECT_EQ(positionText(10, 280), "10.00000 N 80.00000 W");
  EXPECT_EQ(positionText(std::nan(""), 5), "nan 5.00000 E");
}
