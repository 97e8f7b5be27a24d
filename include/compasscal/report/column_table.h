// compasscal: an output table declared once, as a list of columns — name,
// units, CF long_name, kind and formatting, and how a row gives its value —
// and written from that list: the CSV header and its rows (writeCsv), and
// any other format that walks the same list (e.g. a CF netCDF writer: one
// variable per column, with its units and long_name).  To add a column to
// an output, add one entry to its table.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "compasscal/core/csv_text.h"

namespace compasscal {

/// How a column's values are kept and written.
enum class ColumnKind {
  kReal,     ///< a number with `decimals` digits after the point; NaN: empty cell
  kInteger,  ///< a whole number; NaN: empty cell
  kTime,     ///< UTC, s since 1970; CSV: ISO 8601, empty when not > 0
  kText,     ///< text; CSV: quoted (RFC 4180) when it holds a comma, quote or newline
};

/// One column of a table whose rows are of type Row.
template <class Row>
struct Column {
  std::string name;       ///< CSV header and variable name (units spelled in it where the CSV has them)
  std::string units;      ///< UDUNITS spelling ("cm s-1", "degree", "nT", "1"); "" for text
  std::string long_name;  ///< CF long_name: what the value is
  ColumnKind kind = ColumnKind::kReal;
  int decimals = 3;       ///< kReal: digits after the decimal point in the CSV
  std::function<double(const Row&)> number;     ///< kReal, kInteger, kTime (NaN: none)
  std::function<std::string(const Row&)> text;  ///< kText
};

/// A number column (units, CF long_name, digits after the point).
template <class Row>
Column<Row> realColumn(std::string name, std::string units, std::string long_name, int decimals,
                       std::function<double(const Row&)> get) {
  Column<Row> c;
  c.name = std::move(name);
  c.units = std::move(units);
  c.long_name = std::move(long_name);
  c.kind = ColumnKind::kReal;
  c.decimals = decimals;
  c.number = std::move(get);
  return c;
}

/// A whole-number column (dimensionless: a count or an identifier).
template <class Row>
Column<Row> integerColumn(std::string name, std::string long_name,
                          std::function<double(const Row&)> get) {
  Column<Row> c = realColumn<Row>(std::move(name), "1", std::move(long_name), 0, std::move(get));
  c.kind = ColumnKind::kInteger;
  return c;
}

/// A text column.
template <class Row>
Column<Row> textColumn(std::string name, std::string long_name,
                       std::function<std::string(const Row&)> get) {
  Column<Row> c;
  c.name = std::move(name);
  c.long_name = std::move(long_name);
  c.kind = ColumnKind::kText;
  c.text = std::move(get);
  return c;
}

/// The CSV text of a number of the given kind ("" for NaN; "-0.000" is
/// written "0.000").
std::string formatNumberCell(ColumnKind kind, int decimals, double value);

/// A text with its commas and line breaks replaced by ';' (free-text notes
/// kept on one line and in one unquoted field, as the CSV outputs have
/// always written them).
std::string oneLineNote(std::string text);

/// The CSV text of one cell.
template <class Row>
std::string csvCell(const Column<Row>& column, const Row& row) {
  if (column.kind == ColumnKind::kText) return csvField(column.text(row));
  return formatNumberCell(column.kind, column.decimals, column.number(row));
}

/// Write the header line and one line per row.
template <class Row, class Rows>
void writeCsv(std::ostream& out, const std::vector<Column<Row>>& columns, const Rows& rows) {
  for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c].name;
  out << '\n';
  for (const Row& row : rows) {
    for (std::size_t c = 0; c < columns.size(); ++c)
      out << (c ? "," : "") << csvCell(columns[c], row);
    out << '\n';
  }
}

}  // namespace compasscal
