// compasscal: the paper's 4° grid search of the sinusoid (a, b) with the
// running mean of the error grids (paper §3.2), kept as a cross-check.
#pragma once

#include <string>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// The grid search's settings (config model.grid).
struct GridSettings {
  double step_deg = 4.0;    ///< grid step, deg, > 0
  double range_deg = 80.0;  ///< a and b in [-range, range], deg, in (0, 170]
                            ///< (range / step <= 200: at most 401 x 401 points)
  int running_mean = 5;     ///< stations in the running mean, >= 1

  /// Are the settings usable (as Ceres' Solver::Options::IsValid)? false,
  /// with the reason in *error (may be null), if not.
  bool IsValid(std::string* error) const;
};

/// A square grid of (a, b) values: a_i = -range + i*step, b_k likewise.
struct ErrorGrid {
  double range_deg = 80, step_deg = 4;
  int n = 0;                    ///< points per axis
  std::vector<double> error;    ///< n*n, error[i*n + k] at (a_i, b_k), m/s
  double a(int i) const { return -range_deg + i * step_deg; }
  double b(int k) const { return -range_deg + k * step_deg; }
};

/// The velocity error magnitude of one station at every grid point:
/// sqrt(mean_v |V_v(a, b) - S_v|^2) over the given virtual casts, m/s.
/// range_deg, step_deg > 0.
ErrorGrid stationErrorGrid(const std::vector<const VirtualCast*>& casts,
                           double range_deg, double step_deg);

/// Grid minimum of one grid: (a, b) in degrees.
void gridMinimum(const ErrorGrid& g, double* a_deg, double* b_deg, double* error);

/// The paper's running mean: for each station k of a compass segment (grids
/// in station order), average the grids of the `window` stations centred on
/// k (truncated at the segment's ends) and take the minimum.  a_deg, b_deg
/// get one value per grid.  window >= 1.
void runningMeanMinimum(const std::vector<const ErrorGrid*>& segment, int window,
                        std::vector<double>* a_deg, std::vector<double>* b_deg);

/// Curvature-based flatness of a station's grid: the error range
/// (max - min) within ±(2 steps) of the minimum, m/s.  Small values mean a
/// flat, poorly determined surface.
double gridContrast(const ErrorGrid& g);

}  // namespace compasscal
