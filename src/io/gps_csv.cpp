#include "compasscal/io/gps_csv.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/bounded_file.h"

namespace compasscal {

namespace {

[[noreturn]] void fail(const std::string& path, std::size_t line, const std::string& what) {
  throw std::runtime_error(path + (line ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    f.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return f;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool parseNumber(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || errno == ERANGE) return false;
  *out = v;
  return true;
}

// ISO 8601 UTC: digits, '-', ':', '.', 'T' or ' ' and an optional final 'Z'.
double parseTimeField(const std::string& s, std::string* why) {
  double x;
  if (parseNumber(s, &x)) {
    if (!std::isfinite(x)) {
      *why = "time " + quotedText(s) + " is not finite";
      return NAN;
    }
    return x;
  }
  std::string body = s;
  if (!body.empty() && (body.back() == 'Z' || body.back() == 'z')) body.pop_back();
  const auto tpos = body.find_first_of("Tt ");
  if (tpos != std::string::npos && body.find_first_of("+-", tpos) != std::string::npos) {
    *why = "time " + quotedText(s) + " has a time-zone offset; give UTC (suffix Z or none)";
    return NAN;
  }
  for (std::size_t i = 0; i < body.size(); ++i) {
    const char c = body[i];
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == ':' || c == '.' ||
          (i == tpos && (c == 'T' || c == 't' || c == ' ')))) {
      *why = "time " + quotedText(s) + " is neither seconds since 1970 nor ISO 8601 UTC";
      return NAN;
    }
  }
  try {
    if (tpos != std::string::npos) body[tpos] = 'T';
    return parseIsoTime(body);
  } catch (const std::invalid_argument&) {
    *why = "time " + quotedText(s) + " is neither seconds since 1970 nor ISO 8601 UTC";
    return NAN;
  }
}

}  // namespace

Navigation readGpsCsv(const std::string& path) {
  std::istringstream in;
  try {
    in.str(readBoundedFile(path, kMaxGpsCsvFileBytes, "a year of fixes once a second is about 1.5 GB"));
  } catch (const BoundedReadError& e) {
    fail(path, 0, e.what());
  }
  Navigation nav;
  nav.source = path;
  nav.row_name = "line";
  std::string line;
  std::size_t line_no = 0;
  int it = -1, ilat = -1, ilon = -1;
  std::size_t needed = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = splitCsv(t);
    if (!have_header) {
      for (std::size_t c = 0; c < f.size(); ++c) {
        const std::string n = lower(f[c]);
        if (n == "time" && it < 0) it = static_cast<int>(c);
        else if ((n == "lat" || n == "latitude") && ilat < 0) ilat = static_cast<int>(c);
        else if ((n == "lon" || n == "longitude") && ilon < 0) ilon = static_cast<int>(c);
      }
      if (it < 0 || ilat < 0 || ilon < 0)
        fail(path, line_no, "header " + quotedText(t, 80) + " must name columns time, lat and lon");
      needed = f.size();
      have_header = true;
      continue;
    }
    // a trailing comma (an empty last field) shifts nothing
    const bool trailing_empty = f.size() == needed + 1 && trim(f.back()).empty();
    if (f.size() != needed && !trailing_empty)  // a decimal comma ("38,5") or a lost field shifts the columns
      fail(path, line_no, std::to_string(f.size()) + " comma-separated fields, but the header has " +
                              std::to_string(needed) + (f.size() > needed ? " (decimal commas?)" : ""));
    std::string why;
    NavFix fix{};
    fix.row = line_no;
    fix.time = parseTimeField(f[static_cast<std::size_t>(it)], &why);
    if (!why.empty()) fail(path, line_no, why);
    if (!isPlausibleMeasurementTime(fix.time))
      fail(path, line_no, "time " + quotedText(f[static_cast<std::size_t>(it)]) + " " +
                              implausibleTimeText(fix.time));
    if (!parseNumber(f[static_cast<std::size_t>(ilat)], &fix.lat) || !std::isfinite(fix.lat) ||
        fix.lat < -90.0 || fix.lat > 90.0)
      fail(path, line_no, "latitude " + quotedText(f[static_cast<std::size_t>(ilat)]) + " is not a number in [-90, 90]");
    if (!parseNumber(f[static_cast<std::size_t>(ilon)], &fix.lon) || !std::isfinite(fix.lon) ||
        fix.lon < -180.0 || fix.lon >= 360.0)
      fail(path, line_no, "longitude " + quotedText(f[static_cast<std::size_t>(ilon)]) + " is not a number in [-180, 360)");
    if (fix.lon >= 180.0) fix.lon -= 360.0;
    nav.fixes.push_back(fix);
  }
  if (!have_header) fail(path, line_no, "empty file: no 'time,lat,lon' header");
  if (nav.fixes.empty()) fail(path, line_no, "no fixes after the header");
  std::stable_sort(nav.fixes.begin(), nav.fixes.end(),
                   [](const NavFix& a, const NavFix& b) { return a.time < b.time; });
  return nav;
}

}  // namespace compasscal
