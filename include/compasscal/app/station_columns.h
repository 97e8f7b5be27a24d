// compasscal: the columns of stations.csv, declared once (report/column_table.h).
// Every per-station output — the CSV, and a CF netCDF of the same values —
// walks this list; to add a column, add one entry in station_columns.cpp.
#pragma once

#include <vector>

#include "compasscal/app/cruise_run.h"
#include "compasscal/report/column_table.h"
#include "compasscal/report/stations_netcdf.h"

namespace compasscal {

using StationColumn = Column<StationResult>;

/// The per-station columns of a run, in output order: position and
/// reduction diagnostics; per virtual cast its SADCP velocity and each
/// model's misfit (the truth's only when the run has truth); the fitted
/// parameters of every estimator; the raw-file diagnostics; the skip reason.
/// The getters refer to `result`, which must outlive the columns.
std::vector<StationColumn> stationColumns(const CruiseResult& result);

/// Name, units, long_name and kind of every column stationColumns can give
/// (the truth's included), for writing stations.nc from a stations.csv.
std::vector<ColumnAttributes> stationColumnAttributes();

}  // namespace compasscal
