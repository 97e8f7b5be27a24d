// compasscal: a cruise and its stations as plain data (what the readers and
// the simulator produce; the reduction takes one station at a time).
#pragma once

#include <string>
#include <vector>

#include "compasscal/core/ladcp_cast.h"
#include "compasscal/core/navigation.h"
#include "compasscal/core/sadcp_profiles.h"

namespace compasscal {

/// One station (cast): its number, the compass segment it belongs to, and
/// the heads of the LADCP.
struct Station {
  int number = 0;           ///< station number, as in the files, > 0
  std::string segment;      ///< compass segment name ("" until assigned)
  LadcpCast cast;           ///< the primary head (down-looking as a rule)
  /// Up-looking head (looks_down false, bins above the package) with its
  /// own compass; empty unless has_up.
  LadcpCast up;
  bool has_up = false;
};

/// A cruise: stations in time order, the shipboard ADCP record and the
/// ship's navigation.
struct Cruise {
  std::string name;
  std::vector<Station> stations;
  SadcpProfiles sadcp;
  Navigation navigation;    ///< may be derived from sadcp (navigationFromSadcp)
};

}  // namespace compasscal
