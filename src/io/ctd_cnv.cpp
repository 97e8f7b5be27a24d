#include "compasscal/io/ctd_cnv.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/bounded_file.h"

namespace compasscal {

const std::vector<EnumName<CnvTimeReference>>& enumNames(CnvTimeReference) {
  static const std::vector<EnumName<CnvTimeReference>> t = {
      {CnvTimeReference::kAuto, "auto"},
      {CnvTimeReference::kStartTime, "start_time"},
      {CnvTimeReference::kSystemUtc, "system_utc"},
      {CnvTimeReference::kNmeaUtc, "nmea_utc"}};
  return t;
}

namespace {

/// The white space of a CNV line: the six ASCII characters of the "C"
/// locale's isspace, whatever locale the calling program set (the format
/// is ASCII), and without a library call per character.
inline bool isCnvSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}


constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Sea-Bird's timeQ counts seconds from 2000-01-01T00:00:00Z.
constexpr double kEpoch2000 = 946684800.0;
// The deepest ocean is 11 000 m (about 11 200 dbar); a CTD on deck reads a
// few dbar below zero.
constexpr double kMaxPressureDbar = 12000;
constexpr double kMinPressureDbar = -100;

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && isCnvSpace(s[b])) ++b;
  while (e > b && isCnvSpace(s[e - 1])) --e;
  return s.substr(b, e - b);
}

bool startsWith(const std::string& s, const char* prefix) {
  return s.compare(0, std::strlen(prefix), prefix) == 0;
}

[[noreturn]] void fail(const std::string& path, std::size_t line,
                       const std::string& what) {
  std::ostringstream os;
  os << path;
  if (line > 0) os << ":" << line;
  os << ": " << what;
  throw std::runtime_error(os.str());
}

// Text after the first '=' of a header line, trimmed.
std::string valueAfterEquals(const std::string& line) {
  const auto eq = line.find('=');
  return eq == std::string::npos ? std::string() : trim(line.substr(eq + 1));
}

// Parse a whole token as a finite double; false on garbage.  std::from_chars
// rounds as strtod does (correctly), without a copy of the token or the
// locale; a leading '+' is allowed as strtod allows it.
bool parseDouble(const char* b, const char* e, double* out) {
  if (b != e && *b == '+' && e - b > 1 && b[1] != '-' && b[1] != '+') ++b;
  double v = 0;
  const auto r = std::from_chars(b, e, v, std::chars_format::general);
  if (r.ec != std::errc() || r.ptr != e || b == e) return false;
  if (!std::isfinite(v)) return false;  // Sea-Bird writes the bad flag, never nan/inf
  *out = v;
  return true;
}

int monthFromName(const std::string& m) {
  static const char* names[] = {"jan", "feb", "mar", "apr", "may", "jun",
                                "jul", "aug", "sep", "oct", "nov", "dec"};
  if (m.size() < 3) return 0;
  std::string low;
  for (char c : m.substr(0, 3)) low += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (int i = 0; i < 12; ++i)
    if (low == names[i]) return i + 1;
  return 0;
}

bool isBad(double v, double bad_flag) {
  if (!std::isfinite(bad_flag)) return false;
  // Sea-Bird prints the flag in a fixed format; compare to a relative tolerance.
  return std::fabs(v - bad_flag) <= 1e-6 * std::fabs(bad_flag) ||
         (bad_flag == 0.0 && v == 0.0);
}

}  // namespace

double parseSeabirdTime(const std::string& text) {
  std::string t = text;
  const auto br = t.find('[');
  if (br != std::string::npos) t = t.substr(0, br);
  std::istringstream is(t);
  std::string mon, hms, extra;
  int day = 0, year = 0;
  if (!(is >> mon >> day >> year >> hms) || (is >> extra))
    throw std::invalid_argument("not a Sea-Bird time 'Mon DD YYYY hh:mm:ss': '" + text + "'");
  const int month = monthFromName(mon);
  int h = -1, mi = -1;
  double s = -1;
  char c1 = 0, c2 = 0;
  std::istringstream hs(hms);
  std::string rest;
  if (month == 0 || !(hs >> h >> c1 >> mi >> c2 >> s) || c1 != ':' || c2 != ':' ||
      (hs >> rest) || day < 1 || day > 31 || year < 1900 || year > 2200 ||
      h < 0 || h > 23 || mi < 0 || mi > 59 || s < 0 || s > 60)
    throw std::invalid_argument("not a Sea-Bird time 'Mon DD YYYY hh:mm:ss': '" + text + "'");
  return utcSeconds(year, month, day, h, mi, s);
}

double parseNmeaPosition(const std::string& text) {
  std::string t = trim(text);
  if (t.empty()) throw std::invalid_argument("empty NMEA position");
  const char hemi = static_cast<char>(std::toupper(static_cast<unsigned char>(t.back())));
  if (hemi != 'N' && hemi != 'S' && hemi != 'E' && hemi != 'W')
    throw std::invalid_argument("NMEA position without hemisphere N/S/E/W: '" + text + "'");
  std::istringstream is(t.substr(0, t.size() - 1));
  double deg = 0, min = 0;
  std::string extra;
  if (!(is >> deg >> min) || (is >> extra) || deg < 0 || deg != std::floor(deg) ||
      min < 0 || min >= 60)
    throw std::invalid_argument("not an NMEA position 'DDD MM.mm H': '" + text + "'");
  double v = deg + min / 60.0;
  const double limit = (hemi == 'N' || hemi == 'S') ? 90.0 : 180.0;
  if (v > limit) throw std::invalid_argument("NMEA position out of range: '" + text + "'");
  if (hemi == 'S' || hemi == 'W') v = -v;
  return v;
}

int CtdCast::columnIndex(const std::string& name) const {
  for (std::size_t c = 0; c < column_names.size(); ++c)
    if (column_names[c] == name) return static_cast<int>(c);
  return -1;
}

std::vector<double> CtdCast::column(const std::string& name) const {
  const int c = columnIndex(name);
  if (c < 0) throw std::out_of_range(source + ": no column '" + name + "'");
  const std::size_t nc = column_names.size();
  std::vector<double> out(scans());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = values[i * nc + static_cast<std::size_t>(c)];
  return out;
}

CtdCast readCtdCnv(const std::string& path, CnvTimeReference reference) {
  std::istringstream in;
  try {
    in.str(readBoundedFile(path, kMaxCnvFileBytes, "a 6-hour cast at 24 Hz is about 80 MB"));
  } catch (const BoundedReadError& e) {
    fail(path, 0, e.what());
  }
  return readCtdCnv(in, path, reference);
}

namespace {

/// Where the reader is in the file, and what the header promised.
struct CnvReadState {
  const std::string& path;
  std::size_t line_no = 0;
  long nquan = -1;    ///< '# nquan', -1: absent
  long nvalues = -1;  ///< '# nvalues', -1: absent
};

/// The next line without its '\r' (and a UTF-8 byte-order mark on line 1).
bool nextLine(std::istream& in, CnvReadState* st, std::string* line) {
  if (!std::getline(in, *line)) return false;
  ++st->line_no;
  if (!line->empty() && line->back() == '\r') line->pop_back();
  if (st->line_no == 1 && line->size() >= 3 && static_cast<unsigned char>((*line)[0]) == 0xEF &&
      static_cast<unsigned char>((*line)[1]) == 0xBB &&
      static_cast<unsigned char>((*line)[2]) == 0xBF)
    line->erase(0, 3);
  return true;
}

long headerCount(const std::string& line, const CnvReadState& st, const char* key, long max) {
  const std::string v = valueAfterEquals(line);
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < (max > 0 ? 1 : 0) || (max > 0 && n > max))
    fail(st.path, st.line_no,
         std::string("bad '") + key + "' value '" + printableExcerpt(v, 40) + "'");
  return n;
}

/// "# interval = seconds: 1" or "# interval = decibars: 1"
void parseInterval(const std::string& line, const CnvReadState& st, CtdCast* cast) {
  const std::string v = valueAfterEquals(line);
  const auto colon = v.find(':');
  if (colon == std::string::npos)
    fail(st.path, st.line_no, "bad '# interval' line '" + printableExcerpt(v, 40) + "'");
  cast->interval_unit = trim(v.substr(0, colon));
  const std::string num = trim(v.substr(colon + 1));
  double x;
  if (!parseDouble(num.data(), num.data() + num.size(), &x) || !(x > 0))
    fail(st.path, st.line_no, "bad '# interval' value '" + printableExcerpt(num, 40) + "'");
  if (cast->interval_unit == "seconds") cast->interval_s = x;
}

/// "# name 1 = prDM: Pressure, Digiquartz [db]"
void parseColumnName(const std::string& line, const CnvReadState& st, CtdCast* cast) {
  const auto eq = line.find('=');
  if (eq == std::string::npos) fail(st.path, st.line_no, "'# name' line without '='");
  const std::string idx_text = trim(line.substr(7, eq - 7));
  char* end = nullptr;
  const long idx = std::strtol(idx_text.c_str(), &end, 10);
  if (idx_text.empty() || *end != '\0')
    fail(st.path, st.line_no,
         "bad column index '" + printableExcerpt(idx_text, 40) + "' in '# name' line");
  if (idx != static_cast<long>(cast->column_names.size()))
    fail(st.path, st.line_no,
         "'# name " + printableExcerpt(idx_text, 40) + "' out of order (expected " +
             std::to_string(cast->column_names.size()) + ")");
  const std::string rest = trim(line.substr(eq + 1));
  const auto colon = rest.find(':');
  std::string shortname = trim(rest.substr(0, colon));
  if (shortname.empty()) fail(st.path, st.line_no, "empty column name in '# name' line");
  cast->column_names.push_back(shortname);
  cast->column_descriptions.push_back(colon == std::string::npos ? std::string()
                                                                 : trim(rest.substr(colon + 1)));
}

/// One '*' or '#' header line: the keys the reader knows, the rest ignored.
void parseHeaderLine(const std::string& line, CnvReadState* st, CtdCast* cast) {
  if (startsWith(line, "* NMEA Latitude")) {
    cast->lat = parseNmeaPosition(valueAfterEquals(line));
  } else if (startsWith(line, "* NMEA Longitude")) {
    cast->lon = parseNmeaPosition(valueAfterEquals(line));
  } else if (startsWith(line, "* NMEA UTC")) {
    cast->nmea_utc = parseSeabirdTime(valueAfterEquals(line));
  } else if (startsWith(line, "* System UTC")) {
    cast->system_utc = parseSeabirdTime(valueAfterEquals(line));
  } else if (startsWith(line, "# start_time")) {
    const std::string value = valueAfterEquals(line);
    cast->header_start_time = parseSeabirdTime(value);
    const std::size_t open = value.find('['), close = value.rfind(']');
    if (open != std::string::npos && close != std::string::npos && close > open)
      cast->start_time_note = trim(value.substr(open + 1, close - open - 1));
  } else if (startsWith(line, "# nquan")) {
    st->nquan = headerCount(line, *st, "# nquan", 10000);
  } else if (startsWith(line, "# nvalues")) {
    st->nvalues = headerCount(line, *st, "# nvalues", 0);
  } else if (startsWith(line, "# bad_flag")) {
    const std::string v = valueAfterEquals(line);
    double f;
    if (!parseDouble(v.data(), v.data() + v.size(), &f))
      fail(st->path, st->line_no, "bad '# bad_flag' value '" + printableExcerpt(v, 40) + "'");
    cast->bad_flag = f;
  } else if (startsWith(line, "# interval")) {
    parseInterval(line, *st, cast);
  } else if (startsWith(line, "# name ")) {
    parseColumnName(line, *st, cast);
  }
}

/// The header up to and including '*END*'.
void readHeader(std::istream& in, CnvReadState* st, CtdCast* cast) {
  std::string line;
  bool seen_end = false;
  while (nextLine(in, st, &line)) {
    if (startsWith(line, "*END*")) {
      seen_end = true;
      break;
    }
    if (line.empty()) continue;
    if (line[0] != '*' && line[0] != '#')
      fail(st->path, st->line_no, "header line does not start with '*' or '#' before *END*: '" +
                                      printableExcerpt(line, 60) + "'");
    try {
      parseHeaderLine(line, st, cast);
    } catch (const std::invalid_argument& e) {
      fail(st->path, st->line_no, printableExcerpt(e.what(), 200));
    }
  }
  if (!seen_end)
    fail(st->path, st->line_no, "no '*END*' line: header truncated or not a Sea-Bird .cnv file");
  const std::size_t nc = cast->column_names.size();
  if (nc == 0) fail(st->path, st->line_no, "header has no '# name' column lines");
  if (st->nquan >= 0 && static_cast<std::size_t>(st->nquan) != nc)
    fail(st->path, st->line_no, "'# nquan = " + std::to_string(st->nquan) + "' but " +
                                    std::to_string(nc) + " '# name' lines");
}

/// The columns the reader uses (-1: absent).
struct CnvColumns {
  int time_s = -1, time_j = -1, time_q = -1, pressure = -1, lat = -1, lon = -1, depth = -1;
};

CnvColumns findColumns(const CnvReadState& st, CtdCast* cast) {
  CnvColumns c;
  c.time_s = cast->columnIndex("timeS");
  c.time_j = cast->columnIndex("timeJ");
  c.time_q = cast->columnIndex("timeQ");
  for (const char* name : {"prDM", "prdM", "prSM"}) {
    c.pressure = cast->columnIndex(name);
    if (c.pressure >= 0) {
      cast->pressure_column = name;
      break;
    }
  }
  if (c.pressure < 0)
    fail(st.path, st.line_no, "no pressure column (prDM, prdM or prSM) in the header");
  c.lat = cast->columnIndex("latitude");
  c.lon = cast->columnIndex("longitude");
  c.depth = cast->columnIndex("depSM");
  return c;
}

/// The reference time: the three header times, in the order auto tries them.
void chooseStartTime(CnvTimeReference reference, const std::string& path, CtdCast* cast) {
  struct TimeBase {
    CnvTimeReference ref;
    double value;
    const char* name;     // start_time_source
    const char* missing;  // the header line that must be there when asked for
  };
  const TimeBase bases[] = {
      {CnvTimeReference::kStartTime, cast->header_start_time, "start_time", "'# start_time'"},
      {CnvTimeReference::kSystemUtc, cast->system_utc, "System UTC", "'* System UTC'"},
      {CnvTimeReference::kNmeaUtc, cast->nmea_utc, "NMEA UTC", "'* NMEA UTC (Time)'"}};
  for (const TimeBase& b : bases) {
    if (reference != CnvTimeReference::kAuto && reference != b.ref) continue;
    if (!std::isfinite(b.value)) {
      if (reference == CnvTimeReference::kAuto) continue;
      fail(path, 0, std::string("header has no ") + b.missing + " line");
    }
    cast->start_time = b.value;
    cast->start_time_source = b.name;
    break;
  }
}

/// One data line's values into row (bad flags as NaN); the number read.
std::size_t parseDataLine(const std::string& line, const CnvReadState& st, const CtdCast& cast,
                          std::vector<double>* row) {
  const std::size_t nc = cast.column_names.size();
  const char* p = line.c_str();
  const char* end = p + line.size();
  std::size_t c = 0;
  while (true) {
    while (p < end && isCnvSpace(*p)) ++p;
    if (p >= end) break;
    const char* q = p;
    while (q < end && !isCnvSpace(*q)) ++q;
    if (c >= nc)
      fail(st.path, st.line_no,
           "data line has more than the " + std::to_string(nc) + " values of the header");
    double v;
    if (!parseDouble(p, q, &v))
      fail(st.path, st.line_no,
           "column " + std::to_string(c) + " (" + printableExcerpt(cast.column_names[c], 40) +
               "): not a number: '" + printableExcerpt(std::string(p, q), 40) + "'");
    (*row)[c++] = isBad(v, cast.bad_flag) ? kNaN : v;
    p = q;
  }
  return c;
}

/// The data lines after '*END*' into cast.values (row-major).
void readData(std::istream& in, CnvReadState* st, int pressure_column, CtdCast* cast) {
  const std::size_t nc = cast->column_names.size();
  std::vector<double> row(nc);
  std::string line;
  while (nextLine(in, st, &line)) {
    const std::size_t c = parseDataLine(line, *st, *cast, &row);
    if (c == 0) continue;  // blank line
    if (c != nc)
      fail(st->path, st->line_no, "data line has " + std::to_string(c) + " values, header names " +
                                      std::to_string(nc) + " (truncated line?)");
    const double p_dbar = row[static_cast<std::size_t>(pressure_column)];
    if (std::isfinite(p_dbar) && (p_dbar > kMaxPressureDbar || p_dbar < kMinPressureDbar))
      fail(st->path, st->line_no,
           "pressure " + numberText(p_dbar) + " dbar (" + cast->pressure_column +
               ") is outside " + numberText(kMinPressureDbar) + ".." +
               numberText(kMaxPressureDbar) +
               " dbar, deeper than any ocean (kPa or Pa instead of dbar?)");
    cast->values.insert(cast->values.end(), row.begin(), row.end());
  }
  const std::size_t ns = cast->values.size() / nc;
  if (ns == 0) fail(st->path, st->line_no, "no data lines after '*END*'");
  if (st->nvalues >= 0 && static_cast<std::size_t>(st->nvalues) != ns)
    fail(st->path, st->line_no,
         "the file has " + std::to_string(ns) + " data lines but the header says '# nvalues = " +
             std::to_string(st->nvalues) + "' (truncated file?)");
}

/// Column ci of the values (nothing if absent).
void copyColumn(const CtdCast& cast, int ci, std::vector<double>* out) {
  if (ci < 0) return;
  const std::size_t nc = cast.column_names.size(), ns = cast.values.size() / nc;
  out->resize(ns);
  for (std::size_t i = 0; i < ns; ++i) (*out)[i] = cast.values[i * nc + static_cast<std::size_t>(ci)];
}

/// UTC per scan from timeQ, else timeJ or timeS against the start time.
void scanTimes(const CnvColumns& col, CtdCast* cast) {
  const std::size_t nc = cast->column_names.size(), ns = cast->values.size() / nc;
  cast->time.assign(ns, kNaN);
  if (col.time_q >= 0) {
    cast->scan_time_column = "timeQ";
    for (std::size_t i = 0; i < ns; ++i)
      cast->time[i] = kEpoch2000 + cast->values[i * nc + static_cast<std::size_t>(col.time_q)];
  } else if (col.time_j >= 0 && std::isfinite(cast->start_time)) {
    cast->scan_time_column = "timeJ";
    // timeJ is the 1-based day of the year (Jan 1 00:00 = 1.0) of the
    // reference time's year; a value far below the reference's day means the
    // cast crossed into the next year.
    int year;
    utcCivil(cast->start_time, &year, nullptr, nullptr, nullptr, nullptr, nullptr);
    const double jan1 = utcSeconds(year, 1, 1);
    const double ref_day = (cast->start_time - jan1) / kSecondsPerDay + 1.0;
    const double next_jan1 = utcSeconds(year + 1, 1, 1);
    for (std::size_t i = 0; i < ns; ++i) {
      const double j = cast->values[i * nc + static_cast<std::size_t>(col.time_j)];
      cast->time[i] = (j < ref_day - 300.0 ? next_jan1 : jan1) + (j - 1.0) * kSecondsPerDay;
    }
  } else if (col.time_s >= 0 && std::isfinite(cast->start_time)) {
    cast->scan_time_column = "timeS";
    for (std::size_t i = 0; i < ns; ++i) cast->time[i] = cast->start_time + cast->elapsed_s[i];
  }
}

}  // namespace

CtdCast readCtdCnv(std::istream& in, const std::string& path, CnvTimeReference reference) {
  CtdCast cast;
  cast.source = path;
  CnvReadState st{path};
  readHeader(in, &st, &cast);
  const CnvColumns col = findColumns(st, &cast);
  chooseStartTime(reference, path, &cast);
  readData(in, &st, col.pressure, &cast);
  copyColumn(cast, col.pressure, &cast.pressure_dbar);
  copyColumn(cast, col.time_s, &cast.elapsed_s);
  copyColumn(cast, col.depth, &cast.depth_m);
  copyColumn(cast, col.lat, &cast.scan_lat);
  copyColumn(cast, col.lon, &cast.scan_lon);
  scanTimes(col, &cast);
  return cast;
}

void requireCtdTimeSeries(const CtdCast& cast) {
  if (!cast.interval_unit.empty() && cast.interval_unit != "seconds")
    throw std::runtime_error(cast.source + ": a profile binned by " + printableExcerpt(cast.interval_unit, 20) +
                             " ('# interval = " + printableExcerpt(cast.interval_unit, 20) +
                             ": ...'), not the CTD time series: give the .cnv of every scan in "
                             "time order (timeS, timeJ or timeQ; '# interval = seconds: ...')");
  std::size_t timed = 0;
  for (double t : cast.time) timed += std::isfinite(t);
  if (timed == 0)
    throw std::runtime_error(cast.source + ": no time per scan (a timeQ column, or timeS or timeJ "
                             "with a '# start_time', '* System UTC' or '* NMEA UTC' header line)");
  double last = -INFINITY;
  for (std::size_t i = 0; i < cast.time.size(); ++i) {
    const double t = cast.time[i];
    if (!std::isfinite(t))
      throw std::runtime_error(cast.source + ": scan " + std::to_string(i) + " has no time");
    if (!isPlausibleMeasurementTime(t))
      throw std::runtime_error(cast.source + ": scan " + std::to_string(i) + " " +
                               implausibleTimeText(t));
    if (!(t > last))
      throw std::runtime_error(cast.source + ": scan " + std::to_string(i) + " (" + isoTime(t) +
                               ") is not after the scan before it: not a time series in time order");
    last = t;
  }
}

}  // namespace compasscal
