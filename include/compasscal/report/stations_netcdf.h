// compasscal: stations.csv as a CF-1.8 netCDF file (stations.nc), so that
// MATLAB and Python read the station table in one call (docs/design.md §9).
// Units and long_names come from the run's column table
// (app/station_columns.h), the same list that writes stations.csv.
#pragma once

#include <string>
#include <vector>

#include "compasscal/report/column_table.h"
#include "compasscal/report/output_tables.h"

namespace compasscal {

/// What a column table says about a column, without its getter.
struct ColumnAttributes {
  std::string name;
  std::string units;      ///< UDUNITS; "" for text
  std::string long_name;
  ColumnKind kind = ColumnKind::kReal;
};

/// The attributes of every column of a column table.
template <class Row>
std::vector<ColumnAttributes> columnAttributes(const std::vector<Column<Row>>& columns) {
  std::vector<ColumnAttributes> a;
  for (const Column<Row>& c : columns) a.push_back({c.name, c.units, c.long_name, c.kind});
  return a;
}

/// Write the station table as netCDF: dimension `station`; every CSV column
/// a variable of the same name with the table's units and long_name: numbers
/// (kReal, kInteger) as double with _FillValue NaN, `station` as int (the
/// instance coordinate), `time` (kTime) as double seconds since 1970 with
/// standard_name time, text as strings; `lat`/`lon` with their standard
/// names and every other variable with coordinates = "time lat lon".  A CSV
/// column the table does not describe is written as numbers when every
/// cell is one, else as text, with its name as long_name and no units.
/// Global attributes Conventions = "CF-1.8", featureType = "point", title,
/// source.  Temporary file + rename; std::runtime_error naming the file.
void writeStationsNetcdf(const CsvTable& stations, const std::vector<ColumnAttributes>& columns,
                         const std::string& cruise, const std::string& path);

}  // namespace compasscal
