// compasscal: how a run tells its caller that a long stage advances; the
// library itself prints nothing (the CLI prints these on stderr).
#pragma once

#include <functional>
#include <string>

namespace compasscal {

/// Progress of a stage: `done` of `total` items finished.
struct RunProgress {
  std::string stage;  ///< "simulate", "reduce", "read+reduce", "grid", "model choice"
  int done = 0;
  int total = 0;
  std::string unit = "stations";  ///< what done and total count ("refits": the model choice's)
};

/// Called as stages advance (from one thread at a time).
using ProgressCallback = std::function<void(const RunProgress&)>;

}  // namespace compasscal
