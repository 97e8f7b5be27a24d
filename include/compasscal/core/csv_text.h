// compasscal: the text of one CSV field and of one CSV line (RFC 4180): a
// field that holds a comma, a quote or a line break is quoted, its quotes
// doubled; a line is split at the commas outside quotes.  Used by every
// CSV the project writes and reads (report/column_table.h, the simulator's
// truth table).
#pragma once

#include <string>
#include <vector>

namespace compasscal {

/// A text as one CSV field: as it is, or quoted with inner quotes doubled
/// when it holds a comma, a quote or a line break.
std::string csvField(const std::string& text);

/// One CSV line's fields, quoted ones unquoted ("" inside a quoted field is
/// one quote; a carriage return outside quotes is dropped).
std::vector<std::string> splitCsvLine(const std::string& line);

}  // namespace compasscal
