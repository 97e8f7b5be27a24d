// compasscal: stations.csv as a CF-1.8 netCDF file (stations.nc), so that
// MATLAB and Python read the station table in one call (docs/design.md §9).
#pragma once

#include <string>

#include "compasscal/report/output_tables.h"

namespace compasscal {

/// Units and long_name of a stations.csv column (CF/UDUNITS units; "" when
/// dimensionless or text).
struct ColumnAttributes {
  std::string units;
  std::string long_name;
};
/// The attributes of a column, from its name (a table of the fixed columns
/// and the pattern CAST_MODEL_COMP_cm_s of the misfits).
ColumnAttributes stationColumnAttributes(const std::string& column);

/// Write the station table as netCDF: dimension `station`, coordinate
/// variables `station` (int) and `time` (double, seconds since
/// 1970-01-01T00:00:00Z, the cast start), `lat`/`lon` as auxiliary
/// coordinates; every other column a variable of the same name: numbers as
/// double with _FillValue NaN, text columns (segment, joint_note, skipped,
/// ...) as strings.  Global attributes Conventions = "CF-1.8",
/// featureType = "point", title, source.  Temporary file + rename.
void writeStationsNetcdf(const CsvTable& stations, const std::string& cruise,
                         const std::string& path);

}  // namespace compasscal
