// compasscal: model choice by the data (docs/design.md §12).  Each candidate
// heading model is refitted K times, each time without one fold of stations
// (station k of a segment in fold k mod K); a held-out station's parameters
// are the linear interpolation in time between its nearest fitted
// neighbours of the same segment (the posterior mean of a random walk, or
// of one that drifts, between two of its points; the nearest neighbour at a
// segment's end); its virtual-cast misfits under that model are scored with
// the fits' robust loss.  The model with the lowest summed score of a
// segment is recommended for it: the cross-validated misfit penalises a
// model's complexity by what it costs in prediction, without counting
// parameters.  This header knows no Ceres.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "compasscal/core/heading_model.h"
#include "compasscal/solvers/joint_fit.h"

namespace compasscal {

/// One candidate's fit of a set of stations: per station its parameter
/// vector (physical units; interpolated for held-out stations).
struct CandidateFit {
  bool ok = false;
  std::string note;  ///< why not
  std::vector<std::vector<double>> params;
};

/// A candidate model: how to fit it to a subset of the stations and what
/// heading model a parameter vector means at a station with field H_nT.
struct ModelCandidate {
  std::string name;  ///< e.g. "constant", "sinusoid", "hard_iron", "deviation_card", "five_term"
  std::function<CandidateFit(const std::vector<JointStation>& train)> fit;
  std::function<HeadingModel(const std::vector<double>& params, double H_nT)> model;
};

struct ModelScore {
  std::string model;
  bool ok = false;       ///< every fold's fit gave parameters
  std::string note;      ///< why not
  double cv = NAN;       ///< summed held-out robust misfit (sigma units squared)
  double delta = NAN;    ///< cv - the segment's lowest cv
  double delta_se = NAN; ///< standard error of delta over the segment's stations
  int stations = 0;      ///< held-out stations scored
};

struct SegmentComparison {
  int segment = 0;
  std::vector<ModelScore> score;  ///< in candidate order
  int best = -1;                  ///< index of the recommended candidate (-1: none)
};

struct ComparisonSettings {
  bool enabled = true;
  int folds = 5;                 ///< K >= 2 (fewer stations: leave one out)
  double loss_scale_cm_s = 5.0;  ///< Huber scale of the score, cm/s, > 0
  /// Threads for the candidates' fold refits (0: the hardware's, 1: serial,
  /// in order); the scores do not depend on it (each refit is independent).
  int threads = 0;

  /// Are the settings usable? false, with the reason in *error (may be
  /// null), if not: folds >= 2, loss_scale_cm_s > 0, threads >= 0.
  bool IsValid(std::string* error) const;
};

/// Compare the candidates on the stations (time order; their segment
/// indices in [0, segments)).  The candidates' fit functions are called
/// concurrently (settings.threads) and must not share mutable state.
/// Throws std::invalid_argument for invalid settings.
std::vector<SegmentComparison> compareModels(const std::vector<JointStation>& stations,
                                             int segments,
                                             const std::vector<ModelCandidate>& candidates,
                                             const ComparisonSettings& settings);

}  // namespace compasscal
