// compasscal: the figures an oceanographer judges a compass calibration by
// (after Hummon & Firing 2000, Figs. 5-7, 10-18, 20), drawn with PLplot from
// a run's output files into OUT/figures/ as PNG and SVG (docs/design.md §9).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "compasscal/report/output_tables.h"

namespace compasscal {

/// One figure written.
struct FigureFile {
  std::string name;     ///< file stem, e.g. "misfit_orig"
  std::string png;      ///< path relative to the output folder ("figures/NAME.png")
  std::string svg;      ///< the same as SVG ("" when not written)
  std::string title;    ///< one line
  std::string caption;  ///< what it shows, units included
  int width_px = 0, height_px = 0;
};

struct FigureOptions {
  int width_px = 1200;   ///< PNG width, pixels (>= 400)
  int height_px = 760;   ///< PNG height, pixels (>= 300)
  bool svg = true;       ///< also write each figure as SVG
  /// processes drawing the figures, 1..16 (PLplot's state is global, so
  /// processes, not threads: runSplitAcrossProcesses); 1 draws them all
  /// in this process.  The files are the same byte for byte either way.
  int processes = 2;
};

/// Draw every figure the run's files support into run.folder/figures/
/// (created): LADCP - SADCP per station for each model present, the fitted
/// a and b per station, the constant offset, the correction amplitude
/// against H, the headings sampled and the flow past the package, the
/// dual-head compass comparison (when compass_comparison.csv has data) and
/// the walks' steps by their evidence and the model choice (when
/// summary.json has them).  Each file is written under a temporary name and
/// renamed; a figure of these names that this call did not draw (an older
/// run's) is removed, no other file.  Throws std::runtime_error naming the file
/// when PLplot cannot write it (e.g. its cairo driver is not installed).
/// Calls from several threads are serialized (PLplot's state is global).
/// Throws std::invalid_argument for a size below 400 x 300 or processes
/// outside 1..16.
std::vector<FigureFile> writeFigures(const RunOutputFolder& run, const FigureOptions& options = {});

/// writeFigures, with `alongside` (when set) run in this process while the
/// other processes draw: another output of the run written meanwhile (the
/// report's stations.nc).  Its exception is thrown here, after every
/// process has finished.
std::vector<FigureFile> writeFiguresAlongside(const RunOutputFolder& run,
                                              const FigureOptions& options,
                                              const std::function<void()>& alongside);

}  // namespace compasscal
