// compasscal: one station's measured headings prepared once for the
// physical misfits (the hard-iron field and the deviation cards rotate every
// contributing ensemble exactly, docs/design.md §4 and §11): the cosine and
// sine of every contributor's reading and the station's distinct readings.
// A run fits each station many times (the segment fits, the walks, the
// model choice's refits of every fold); preparing its headings once per
// station instead of once per fit is the saving.  The preparation is
// opaque here (its layout is the solvers' own) and knows no Ceres.
// Results equal those of preparing per fit to rounding (the summed weights).
#pragma once

#include <memory>
#include <vector>

#include "compasscal/reduce/virtual_cast.h"

namespace compasscal {

/// The prepared headings of one list of virtual casts (opaque).
struct StationHeadings;

/// Prepare the headings of casts (each VirtualCast must outlive the result
/// and keep its heading_deg and weight: the preparation holds the weights
/// summed per distinct reading).  A fit given a preparation of other casts
/// than its own prepares its own instead: never a wrong rotation.
std::shared_ptr<const StationHeadings> prepareStationHeadings(
    const std::vector<const VirtualCast*>& casts);

}  // namespace compasscal
