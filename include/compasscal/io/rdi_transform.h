// compasscal: RDI coordinate transformations, after Teledyne RDI's "ADCP
// Coordinate Transformation: Formulas and Calculations".
//
//  * Beam -> instrument (Janus, 4 beams): with a = 1 / (2 sin theta),
//    b = 1 / (4 cos theta), d = a / sqrt 2, c = +1 convex, -1 concave:
//        X = c a (b1 - b2),  Y = c a (b4 - b3),
//        Z = b (b1 + b2 + b3 + b4),  E = d (b1 + b2 - b3 - b4).
//    Beam velocities are positive towards the transducer; X Y Z then give
//    the water velocity relative to the instrument.  With exactly one beam
//    bad, the optional 3-beam solution replaces it by the value that makes
//    the error velocity zero (b1 + b2 = b3 + b4) and reports E as NaN (it is
//    not measured).
//  * Instrument -> earth: earth = M inst with M = H P R,
//        H = [ cH  sH  0; -sH  cH  0; 0 0 1 ]
//        P = [ 1 0 0; 0 cP -sP; 0 sP cP ]
//        R = [ cR 0 sR; 0 1 0; -sR 0 cR ]
//    (h heading, p pitch, r roll as recorded).  RDI's tilt sensors measure
//    pitch about an axis that moves with roll, so the pitch used is
//    P = atan(tan p cos r) (with the recorded roll r); an up-looking
//    instrument then uses R = r + 180 deg.  The error velocity passes through.
//  * Heading: the recorded heading EH is used as it is.  RDI firmware adds the
//    heading bias EB (and alignment EA) to its compass reading before it
//    records EH, so nothing is added here (dolfyn does the same: for a file
//    with EB = 17 deg its orientation matrix uses EH unchanged).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "compasscal/io/pd0_reader.h"

namespace compasscal {

using Matrix3 = std::array<std::array<double, 3>, 3>;
using Matrix4 = std::array<std::array<double, 4>, 4>;
using Vector4 = std::array<double, 4>;

/// The beam angles (from the vertical) toInstrumentVelocities accepts, deg:
/// RDI makes 15, 20, 25 and 30 deg heads; outside 1..60 deg the fixed
/// leader's value is taken as corrupt, not as a head.
constexpr double kMinBeamAngleDeg = 1;
constexpr double kMaxBeamAngleDeg = 60;

/// RDI's beam -> instrument matrix: (X, Y, Z, E) = B (b1, b2, b3, b4).
/// beam_angle_deg in (0, 90), convex true for convex heads.
Matrix4 beamToInstrumentMatrix(double beam_angle_deg, bool convex);

/// Beam velocities (any unit, NaN = bad) -> instrument (X, Y, Z, E), same
/// unit.  With exactly one NaN beam and allow_three_beam, the 3-beam solution
/// (E = NaN); with two or more bad beams (or one without 3-beam) all NaN.
Vector4 beamToInstrument(const Vector4& beam, double beam_angle_deg, bool convex,
                         bool allow_three_beam);
/// The same with the matrix of beamToInstrumentMatrix given (computed once
/// per file rather than per sample).
Vector4 beamToInstrument(const Vector4& beam, const Matrix4& beam_to_instrument,
                         bool allow_three_beam);

/// Instrument -> earth rotation M (earth = M inst) for the recorded heading,
/// pitch and roll (deg; heading any real, |pitch|, |roll| < 90), with RDI's
/// pitch correction P = atan(tan p cos r) and, when looks_up, roll + 180 deg.
Matrix3 instrumentToEarthMatrix(double heading_deg, double pitch_deg, double roll_deg,
                                bool looks_up);

/// Rotate (X, Y, Z, E) by M: (E, N, U, E) = (M (X Y Z), E).
Vector4 instrumentToEarth(const Vector4& inst, const Matrix3& m);

/// Options of the file-level transforms.
struct Pd0TransformOptions {
  bool three_beam = true;  ///< allow 3-beam solutions with one bad beam
};

/// Velocities of a whole file in one frame, m/s, NaN = bad.
struct Pd0Velocities {
  Pd0Coordinates frame = Pd0Coordinates::Earth;  ///< frame of the values
  std::size_t ensembles = 0;
  std::size_t cells = 0;
  /// ensembles x cells x 4: value(j, c, k) = vel[(j * cells + c) * 4 + k];
  /// k = beam 1..4, or X Y Z E, or east north up error.
  std::vector<double> vel;
  /// ensembles x 4 bottom-track velocity in the same frame (NaN when the
  /// ensemble has no bottom track).
  std::vector<double> bt;
  double at(std::size_t j, std::size_t c, std::size_t k) const {
    return vel[(j * cells + c) * 4 + k];
  }
};

/// The velocities as recorded (mm/s -> m/s), in the file's frame.  Files with
/// fewer than 4 beams get NaN for the missing components.
Pd0Velocities recordedVelocities(const Pd0File& file);

/// Instrument-frame velocities, m/s: beam data transformed with the file's
/// beam angle and convex/concave; instrument data as recorded.  Throws
/// Pd0Error for data recorded in ship or earth coordinates (not invertible
/// without the instrument's tilt handling), with fewer than 4 beams, or with
/// a beam angle outside kMinBeamAngleDeg..kMaxBeamAngleDeg (naming the
/// value and the ensemble whose fixed leader gave it).
Pd0Velocities toInstrumentVelocities(const Pd0File& file,
                                     const Pd0TransformOptions& opt = {});

/// Earth-frame velocities (east, north, up, error), m/s, referenced to the
/// north of the recorded heading (magnetic + EB).  Beam data: beam ->
/// instrument -> earth; instrument data: -> earth; ship data: rotated by the
/// heading only; earth data as recorded.  Ensembles whose attitude is
/// impossible (Pd0Ensemble::attitude_ok false) become NaN when a rotation is
/// needed.  Each ensemble uses its own up/down bit.
Pd0Velocities toEarthVelocities(const Pd0File& file, const Pd0TransformOptions& opt = {});

}  // namespace compasscal
