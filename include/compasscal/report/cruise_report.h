// compasscal: the report of one cruise built from its output folder:
// figures/ (PLplot), stations.nc (CF netCDF of stations.csv) and
// report.html, one self-contained page (docs/design.md §9).
#pragma once

#include <string>
#include <vector>

#include "compasscal/report/figures.h"
#include "compasscal/report/output_tables.h"
#include "compasscal/report/stations_netcdf.h"

namespace compasscal {

/// What writeCruiseReport wrote, relative to the folder.
struct CruiseReportFiles {
  std::vector<FigureFile> figures;
  std::string html = "report.html";
  std::string stations_netcdf = "stations.nc";
};

/// report.html for a run (figures already written): the cruise summary,
/// settings, Table 1, the model choice, the figures (relative paths), the
/// per-station table and every warning and skipped station with its reason.
/// No script, no network; written to a temporary name and renamed.
void writeReportHtml(const RunOutputFolder& run, const std::vector<FigureFile>& figures,
                     const std::string& path);

/// Everything above for the output folder `folder` (which holds a run's
/// stations.csv, table1.csv and summary.json); station_columns: the units
/// and long_names of stations.csv's columns (app/station_columns.h) for
/// stations.nc.  Throws std::runtime_error naming a missing or unreadable
/// file.
CruiseReportFiles writeCruiseReport(const std::string& folder,
                                    const std::vector<ColumnAttributes>& station_columns,
                                    const FigureOptions& options = {});

}  // namespace compasscal
