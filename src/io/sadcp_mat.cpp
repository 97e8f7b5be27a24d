#include "compasscal/io/sadcp_mat.h"
#include "compasscal/io/bounded_file.h"
#include "compasscal/io/mat5_structure.h"
#include "compasscal/io/netcdf_lock.h"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "compasscal/core/conventions.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/io/velocity_units.h"

namespace compasscal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Beyond this a CODAS value is its fill (1e38), as the netCDF reader reads it.
constexpr double kCodasFillThreshold = 1e37;
constexpr double kDatenum1970 = 719529.0;  // MATLAB datenum of 1970-01-01
// Plausible SADCP velocities (docs/design.md §13): the same
// bounds as the CODAS netCDF reader's.
constexpr double kMaxMedianSpeedMs = 2.5;
constexpr double kMinMedianSpeedMs = 0.005;
constexpr double kMaxVelocityMs = 20;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

std::size_t numel(const matvar_t* v) {
  std::size_t n = 1;
  for (int r = 0; r < v->rank; ++r) n *= v->dims[r];
  return n;
}

// Field `name` of a 1 x 1 struct, or nullptr.  Written out rather than
// calling Mat_VarGetStructFieldByName, which dereferences null pointers of
// structs that matio read only partly from a corrupt file.
matvar_t* structField(matvar_t* s, const char* name) {
  if (!s || s->class_type != MAT_C_STRUCT || !s->data || numel(s) != 1) return nullptr;
  const unsigned n = Mat_VarGetNumberOfFields(s);
  char* const* names = Mat_VarGetStructFieldnames(s);
  if (!names || n == 0 || s->nbytes < n * sizeof(matvar_t*)) return nullptr;
  matvar_t* const* fields = static_cast<matvar_t* const*>(s->data);
  for (unsigned i = 0; i < n; ++i)
    if (names[i] && std::strcmp(names[i], name) == 0) return fields[i];
  return nullptr;
}

// A real numeric field as doubles, column-major as MATLAB stores it.
std::vector<double> numericField(const std::string& path, const std::string& sname,
                                 matvar_t* s, const char* field, bool required,
                                 std::size_t* rows = nullptr, std::size_t* cols = nullptr) {
  matvar_t* f = structField(s, field);
  if (!f) {
    if (required) fail(path, "struct '" + sname + "' has no field '" + field + "'");
    return {};
  }
  const std::string where = "field '" + sname + "." + field + "'";
  if (f->isComplex) fail(path, where + " is complex, expected real numbers");
  if (f->rank != 2 || !f->dims)
    fail(path, where + " has " + std::to_string(f->rank) + " dimensions, expected 2");
  const std::size_t n = numel(f);
  const bool numeric = f->class_type == MAT_C_DOUBLE || f->class_type == MAT_C_SINGLE ||
                       (f->class_type >= MAT_C_INT8 && f->class_type <= MAT_C_UINT64);
  if (!numeric)
    fail(path, where + " is not a numeric array (MATLAB class " +
                   std::to_string(static_cast<int>(f->class_type)) + ")");
  if (n > 0 && (!f->data || f->nbytes < n * Mat_SizeOfClass(f->class_type)))
    fail(path, where + " has no or too little data for its " + std::to_string(f->dims[0]) + " x " +
                   std::to_string(f->dims[1]) + " dimensions (corrupt file?)");
  std::vector<double> out(n);
  auto copy = [&](auto* p) {
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(p[i]);
  };
  // matio converts stored types to the class type when it reads the data.
  switch (f->class_type) {
    case MAT_C_DOUBLE: copy(static_cast<const double*>(f->data)); break;
    case MAT_C_SINGLE: copy(static_cast<const float*>(f->data)); break;
    case MAT_C_INT8: copy(static_cast<const std::int8_t*>(f->data)); break;
    case MAT_C_UINT8: copy(static_cast<const std::uint8_t*>(f->data)); break;
    case MAT_C_INT16: copy(static_cast<const std::int16_t*>(f->data)); break;
    case MAT_C_UINT16: copy(static_cast<const std::uint16_t*>(f->data)); break;
    case MAT_C_INT32: copy(static_cast<const std::int32_t*>(f->data)); break;
    case MAT_C_UINT32: copy(static_cast<const std::uint32_t*>(f->data)); break;
    case MAT_C_INT64: copy(static_cast<const std::int64_t*>(f->data)); break;
    case MAT_C_UINT64: copy(static_cast<const std::uint64_t*>(f->data)); break;
    default: fail(path, where + " is not a numeric array (MATLAB class " +
                            std::to_string(static_cast<int>(f->class_type)) + ")");
  }
  if (rows) *rows = f->dims[0];
  if (cols) *cols = f->dims[1];
  return out;
}

// A character field as a string ("" when absent or not a 1-row char array).
std::string charField(matvar_t* s, const char* field) {
  if (!s) return {};
  matvar_t* f = structField(s, field);
  if (!f || f->class_type != MAT_C_CHAR || f->rank != 2 || !f->dims || f->dims[0] != 1 || !f->data) return {};
  const std::size_t n = f->dims[1];
  const std::size_t width = (f->data_type == MAT_T_UINT16 || f->data_type == MAT_T_UTF16) ? 2 : 1;
  if (f->nbytes < n * width) return {};
  std::string out;
  if (f->data_type == MAT_T_UINT16 || f->data_type == MAT_T_UTF16) {
    const auto* p = static_cast<const std::uint16_t*>(f->data);
    for (std::size_t i = 0; i < n; ++i) out += p[i] < 128 ? static_cast<char>(p[i]) : '?';
  } else if (f->data_type == MAT_T_UINT8 || f->data_type == MAT_T_UTF8 || f->data_type == MAT_T_INT8) {
    out.assign(static_cast<const char*>(f->data), n);
  }
  return out;
}

bool isVector(std::size_t r, std::size_t c, std::size_t n) {
  return (r == 1 && c == n) || (c == 1 && r == n);
}

}  // namespace

SadcpProfiles readSadcpMat(const std::string& path, const SadcpMatOptions& options) {
  if (options.year != 0 && (options.year < 1900 || options.year > 2200))
    throw std::invalid_argument(path + ": year " + std::to_string(options.year) + " is not in 1900..2200");
  const std::string not_regular = notARegularFile(path);  // (a FIFO would keep matio waiting)
  if (!not_regular.empty()) fail(path, "cannot open as a MATLAB file: " + not_regular);
  checkMat5File(path);  // (matio trusts what the bytes say: io/mat5_structure.h)
  const NetcdfLock matio_lock;
  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) fail(path, "cannot open as a MATLAB file (missing, unreadable or not a MAT file)");
  const std::string& sname = options.struct_name;
  std::unique_ptr<matvar_t, VarFreer> s(Mat_VarRead(mat.get(), sname.c_str()));
  if (!s) fail(path, "no readable variable '" + sname + "' (missing or corrupt file)");
  if (s->class_type != MAT_C_STRUCT) fail(path, "variable '" + sname + "' is not a struct");
  if (numel(s.get()) != 1) fail(path, "variable '" + sname + "' is a struct array, expected 1 x 1");

  std::size_t nc = 0, np = 0, vr = 0, vc = 0;
  const std::vector<double> u = numericField(path, sname, s.get(), "u", true, &nc, &np);
  const std::vector<double> v = numericField(path, sname, s.get(), "v", true, &vr, &vc);
  if (vr != nc || vc != np)
    fail(path, "'" + sname + ".v' is " + std::to_string(vr) + " x " + std::to_string(vc) + " but '" +
                   sname + ".u' is " + std::to_string(nc) + " x " + std::to_string(np));
  if (nc == 0 || np == 0) fail(path, "'" + sname + ".u' is empty");

  std::size_t dr = 0, dc = 0;
  const std::vector<double> depth = numericField(path, sname, s.get(), "depth", true, &dr, &dc);
  const bool depth_per_profile = (dr == nc && dc == np && np > 1);
  if (!depth_per_profile && !(dr == nc && dc == 1) && !(dr == 1 && dc == nc))
    fail(path, "'" + sname + ".depth' is " + std::to_string(dr) + " x " + std::to_string(dc) +
                   ", expected " + std::to_string(nc) + " cells (u is cells x profiles = " +
                   std::to_string(nc) + " x " + std::to_string(np) + ")");

  auto perProfile = [&](const char* name, bool required) {
    std::size_t r = 0, c = 0;
    std::vector<double> x = numericField(path, sname, s.get(), name, required, &r, &c);
    if (!x.empty() && !isVector(r, c, np))
      fail(path, "'" + sname + "." + name + "' is " + std::to_string(r) + " x " + std::to_string(c) +
                     ", expected one value per profile (" + std::to_string(np) + ")");
    if (x.empty() && required) fail(path, "'" + sname + "." + name + "' is empty");
    return x;
  };
  const std::vector<double> tday = perProfile("tday", false);
  const std::vector<double> matdate = perProfile("matdate", false);
  const std::vector<double> lon = perProfile("lon", false);
  const std::vector<double> lat = perProfile("lat", false);
  if (tday.empty() && matdate.empty())
    fail(path, "struct '" + sname + "' has neither 'tday' nor 'matdate': no profile times");

  matvar_t* notes = structField(s.get(), "notes");
  if (notes && notes->class_type != MAT_C_STRUCT) notes = nullptr;

  // ---- velocity units
  double scale = 0.01;  // CODAS/LDEO convention: cm/s
  const std::string units = charField(notes, "velocity_units");
  try {
    scale = velocityUnitsToMetersPerSecond(units, 0.01);
  } catch (const std::invalid_argument&) {
    fail(path, "'" + sname + ".notes.velocity_units' is '" + printableExcerpt(units, 40) +
                   "', expected 'cm/s', 'mm/s' or 'm/s'");
  }

  // ---- times
  SadcpProfiles out;
  out.source = path;
  out.cells = nc;
  out.time.assign(np, kNaN);
  int year = options.year;
  if (year == 0 && matdate.empty()) {
    const std::string info = charField(notes, "tday_info");
    char* end = nullptr;
    const long y = std::strtol(info.c_str(), &end, 10);
    if (end == info.c_str() + 4 && y >= 1900 && y <= 2200) year = static_cast<int>(y);
    else
      fail(path, "no year for 'tday': the file has no 'matdate' and notes.tday_info (" + quotedText(info) +
                     ") does not start with a year; pass SadcpMatOptions::year");
  }
  for (std::size_t k = 0; k < np; ++k) {
    double t_md = kNaN, t_td = kNaN;
    if (!matdate.empty() && std::isfinite(matdate[k]))
      t_md = (matdate[k] - kDatenum1970) * kSecondsPerDay;
    if (year != 0 && !tday.empty() && std::isfinite(tday[k]))
      t_td = utcSeconds(year, 1, 1) + tday[k] * kSecondsPerDay;
    if (std::isfinite(t_td) && std::isfinite(t_md) && std::fabs(t_td - t_md) > 1.0)
      fail(path, "profile " + std::to_string(k) + ": tday in year " + std::to_string(year) + " gives " +
                     isoTime(t_td) + " but matdate gives " + isoTime(t_md));
    out.time[k] = std::isfinite(t_td) ? t_td : t_md;
  }

  // ---- per-profile arrays (MATLAB is column-major: u(c, k) = u[c + nc * k])
  out.lon = lon.empty() ? std::vector<double>(np, kNaN) : lon;
  out.lat = lat.empty() ? std::vector<double>(np, kNaN) : lat;
  for (std::vector<double>* x : {&out.lon, &out.lat})  // CODAS fill (1e38): no position
    for (double& e : *x)
      if (std::fabs(e) > kCodasFillThreshold) e = kNaN;
  out.u.resize(nc * np);
  out.v.resize(nc * np);
  out.depth.resize(nc * np);
  for (std::size_t k = 0; k < np; ++k) {
    for (std::size_t c = 0; c < nc; ++c) {
      const std::size_t src = c + nc * k, dst = k * nc + c;
      out.u[dst] = u[src] * scale;
      out.v[dst] = v[src] * scale;
      out.depth[dst] = depth_per_profile ? depth[src] : depth[c];
    }
  }
  double last = -INFINITY;
  for (std::size_t k = 0; k < np; ++k) {
    if (!std::isfinite(out.time[k])) continue;
    if (!isPlausibleMeasurementTime(out.time[k]))
      fail(path, "profile " + std::to_string(k) + " " + implausibleTimeText(out.time[k]));
    if (!(out.time[k] > last))
      fail(path, "profile " + std::to_string(k) + " (" + isoTime(out.time[k]) +
                     ") is not after the profile before it: profiles must be in time order");
    last = out.time[k];
  }
  requireSomeVelocity(out.u, out.v, path + ": '" + sname + ".u', '" + sname + ".v'");
  checkVelocityMagnitudes(out.u, out.v,
                          path + ": '" + sname + ".u', '" + sname + ".v' in " +
                              (units.empty() ? "cm/s (no notes.velocity_units)" : printableExcerpt(units, 20)),
                          kMaxMedianSpeedMs, kMaxVelocityMs, kMinMedianSpeedMs);
  return out;
}

}  // namespace compasscal
