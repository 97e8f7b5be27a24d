#include "compasscal/report/column_table.h"

#include <cmath>
#include <cstdio>

#include "compasscal/core/conventions.h"

namespace compasscal {

std::string formatNumberCell(ColumnKind kind, int decimals, double x) {
  if (!std::isfinite(x)) return "";
  char b[64];
  switch (kind) {
    case ColumnKind::kInteger:
      std::snprintf(b, sizeof b, "%lld", static_cast<long long>(std::llround(x)));
      return b;
    case ColumnKind::kTime:
      return x > 0 ? isoTime(x) : "";
    default:
      if (std::fabs(x) < 0.5 * std::pow(10.0, -decimals)) x = 0.0;  // no "-0.000"
      std::snprintf(b, sizeof b, "%.*f", decimals, x);
      return b;
  }
}

std::string oneLineNote(std::string text) {
  for (char& c : text)
    if (c == ',' || c == '\n') c = ';';
  return text;
}

}  // namespace compasscal
