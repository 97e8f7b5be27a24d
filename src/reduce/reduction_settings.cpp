// ReductionSettings::IsValid (cast_reduction.h): the ranges the reduction
// can work with, checked by the library itself, not only by the YAML parser.
#include <string>

#include "compasscal/reduce/cast_reduction.h"

namespace compasscal {

namespace {
// bounds shared with the config reference (README "Config reference")
constexpr double kMinDepthCellM = 0.5, kMaxDepthCellM = 100;
constexpr int kMaxReferenceBin = 255;  // PD0 records at most 255 cells
constexpr double kMaxLayerDepthM = 12000;  // deeper than any ocean
}  // namespace

bool ReductionSettings::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(depth_cell_m >= kMinDepthCellM && depth_cell_m <= kMaxDepthCellM))
    return fail("depth_cell_m must be in [0.5, 100] m");
  if (!enumValid(oscillation_harmonics, "oscillation_harmonics", error)) return false;
  if (!enumValid(barotropic, "barotropic", error)) return false;
  if (!(reference_bin_first >= 1 && reference_bin_last >= reference_bin_first &&
        reference_bin_last <= kMaxReferenceBin))
    return fail("reference bins must be 1-based with 1 <= first <= last <= 255");
  if (!(layer_top_m >= 0 && layer_bottom_m > layer_top_m && layer_bottom_m <= kMaxLayerDepthM))
    return fail("the SADCP layer must have 0 <= layer_top_m < layer_bottom_m <= 12000 m");
  if (!(down_window_s > 0)) return fail("down_window_s must be > 0");
  if (!(up_window_s > 0)) return fail("up_window_s must be > 0");
  if (!(sadcp_sigma_floor > 0)) return fail("sadcp_sigma_floor must be > 0");
  if (!(sadcp_time_slack_s >= 0)) return fail("sadcp_time_slack_s must be >= 0");
  if (!(sadcp_max_distance_km > 0)) return fail("sadcp_max_distance_km must be > 0");
  if (!(nav_max_gap_s > 0)) return fail("nav_max_gap_s must be > 0");
  if (min_ensembles < 2) return fail("min_ensembles must be >= 2");
  if (!(min_layer_coverage > 0 && min_layer_coverage <= 1))
    return fail("min_layer_coverage must be in (0, 1]");
  if (!(oscillation_window_s > 0)) return fail("oscillation_window_s must be > 0");
  if (!(oscillation_min_flow_ms >= 0)) return fail("oscillation_min_flow_ms must be >= 0");
  return true;
}

}  // namespace compasscal
