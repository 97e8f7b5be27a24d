// compasscal: the physics simulator, the test oracle (docs/design.md §5).
//
// Written independently of the reduction: it generates an ocean, a ship
// drifting on station, a package that spins or kites under it, a compass that
// is wrong because of a spurious magnetic field in package coordinates (or a
// prescribed (a, b) walk), the LADCP ensembles the instrument would record and
// the SADCP 5-minute profiles, and it records the truth.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "compasscal/core/cruise.h"
#include "compasscal/core/ladcp_cast.h"
#include "compasscal/core/sadcp_profiles.h"
#include "compasscal/simulate/scenario.h"
#include "compasscal/io/truth_table.h"

namespace compasscal {

/// A simulated station is a Station (cruise.h).
using SimulatedStation = Station;

/// A simulated cruise: a Cruise (its navigation from the SADCP positions)
/// plus the simulator's truth, one row per station in the same order.
struct SimulatedCruise : Cruise {
  std::vector<TruthRow> truth;
};

/// Called after each station with (done, total).
using ProgressFn = std::function<void(int, int)>;

/// Simulate a whole cruise.  Deterministic for a given scenario and seed.
/// Throws std::runtime_error when the magnetic model cannot be loaded or a
/// compass segment's field is at least as strong as the Earth's (the compass
/// would not cover 360°).
SimulatedCruise simulateCruise(const Scenario& scenario,
                               const ProgressFn& progress = nullptr);

/// The compass physics: the heading a compass reads (deg from magnetic north)
/// when the package actually points at actual_deg with a spurious field
/// (forward bf, starboard br, nT) added to the Earth's horizontal field H:
///     theta_M = atan2(H sin theta_A - b_r, H cos theta_A + b_f).
double compassReading(double actual_deg, double bf_nT, double br_nT, double H_nT);

/// The same with soft iron S (row-major {S_ff, S_fs, S_sf, S_ss}, forward/
/// starboard axes, dimensionless) and a mounting offset: the package points
/// mounting_deg clockwise of the compass, so the compass's own heading is
/// package_deg - mounting_deg and it sees M = (I + S) h + b (deviation_card.h).
double cardCompassReading(double package_deg, const double soft_iron[4], double bf_nT,
                          double br_nT, double H_nT, double mounting_deg);

/// The measured heading of a compass whose error is the sinusoid
/// C(theta_M) = a cos theta_M + b sin theta_M: solves theta_M + C(theta_M) =
/// theta_A.  Requires hypot(a, b) < 57° (otherwise theta_M is not unique);
/// throws std::invalid_argument.
double sinusoidCompassReading(double actual_deg, double a_deg, double b_deg);

}  // namespace compasscal
