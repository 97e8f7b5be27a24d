#include "compasscal/io/netcdf_input.h"

#include "compasscal/io/velocity_units.h"

#include <netcdf.h>
#include <netcdf_mem.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_header_check.h"
#include "compasscal/io/netcdf_lock.h"

namespace compasscal {

namespace {

/// Bound on one variable's values from a file on disk (2^28 doubles = 2 GB):
/// more than any cruise's SADCP or cast holds by a factor of 25.
constexpr std::size_t kMaxValuesOnDisk = std::size_t(1) << 28;

std::string joined(const std::vector<std::string>& names) {
  std::string s = "(";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s + ")";
}

}  // namespace

NetcdfInput::NetcdfInput(std::unique_ptr<NetcdfLock> lock, int ncid, std::string name,
                         std::size_t max_values)
    : lock_(std::move(lock)), ncid_(ncid), name_(std::move(name)), max_values_(max_values) {}

NetcdfInput::NetcdfInput(NetcdfInput&& o) noexcept
    : lock_(std::move(o.lock_)), ncid_(o.ncid_), name_(std::move(o.name_)),
      max_values_(o.max_values_) {
  o.ncid_ = -1;
}

NetcdfInput::~NetcdfInput() {
  if (ncid_ >= 0) nc_close(ncid_);
}

NetcdfInput NetcdfInput::open(const std::string& path) {
  checkNetcdfFileHeader(path);  // before netCDF-C trusts the header's sizes
  auto lock = std::make_unique<NetcdfLock>();
  int id = -1;
  const int rc = nc_open(path.c_str(), NC_NOWRITE, &id);
  if (rc != NC_NOERR)
    throw std::runtime_error(path + ": cannot open as netCDF: " + nc_strerror(rc));
  return NetcdfInput(std::move(lock), id, path, kMaxValuesOnDisk);
}

NetcdfInput NetcdfInput::fromMemory(const std::string& name, const void* data, std::size_t size) {
  checkNetcdfHeader(name, static_cast<const std::uint8_t*>(data), size);
  auto lock = std::make_unique<NetcdfLock>();
  int id = -1;
  // NC_NOWRITE: the library reads the bytes and never writes them.
  const int rc = nc_open_mem(name.c_str(), NC_NOWRITE, size, const_cast<void*>(data), &id);
  if (rc != NC_NOERR)
    throw std::runtime_error(name + ": cannot open as netCDF: " + nc_strerror(rc));
  const std::size_t bound = std::max<std::size_t>(std::size_t(1) << 20,
                                                  size > kMaxValuesOnDisk / 64 ? kMaxValuesOnDisk
                                                                               : 64 * size);
  return NetcdfInput(std::move(lock), id, name, bound);
}

void NetcdfInput::fail(const std::string& what) const { throw std::runtime_error(name_ + ": " + what); }

bool NetcdfInput::hasDimension(const std::string& dim) const {
  int d;
  return nc_inq_dimid(ncid_, dim.c_str(), &d) == NC_NOERR;
}

std::size_t NetcdfInput::dimension(const std::string& dim) const {
  int d;
  std::size_t len = 0;
  if (nc_inq_dimid(ncid_, dim.c_str(), &d) != NC_NOERR) fail("no dimension '" + dim + "'");
  if (nc_inq_dimlen(ncid_, d, &len) != NC_NOERR) fail("cannot read dimension '" + dim + "'");
  return len;
}

bool NetcdfInput::hasVariable(const std::string& var) const {
  int v;
  return nc_inq_varid(ncid_, var.c_str(), &v) == NC_NOERR;
}

int NetcdfInput::varId(const std::string& var) const {
  if (var.empty()) return NC_GLOBAL;
  int v;
  if (nc_inq_varid(ncid_, var.c_str(), &v) != NC_NOERR) fail("missing variable '" + var + "'");
  return v;
}

std::vector<std::string> NetcdfInput::dimensionsOf(const std::string& var) const {
  const int v = varId(var);
  int nd = 0;
  if (nc_inq_varndims(ncid_, v, &nd) != NC_NOERR || nd < 0 || nd > NC_MAX_VAR_DIMS)
    fail("variable '" + var + "': cannot read its dimensions");
  std::vector<int> ids(static_cast<std::size_t>(nd));
  if (nd > 0 && nc_inq_vardimid(ncid_, v, ids.data()) != NC_NOERR)
    fail("variable '" + var + "': cannot read its dimensions");
  std::vector<std::string> names;
  for (int id : ids) {
    char buf[NC_MAX_NAME + 1] = {};
    if (nc_inq_dimname(ncid_, id, buf) != NC_NOERR)
      fail("variable '" + var + "': cannot read its dimensions");
    names.emplace_back(buf);
  }
  return names;
}

std::vector<double> NetcdfInput::read(const std::string& var,
                                      const std::vector<std::string>& dims) const {
  const int v = varId(var);
  const std::vector<std::string> have = dimensionsOf(var);
  std::vector<std::string> reversed(have.rbegin(), have.rend());
  const bool transposed = have.size() == 2 && have != dims && reversed == dims;
  if (have != dims && !transposed)
    fail("variable '" + var + "' has dimensions " + joined(have) + ", expected " + joined(dims));
  nc_type type;
  if (nc_inq_vartype(ncid_, v, &type) != NC_NOERR) fail("variable '" + var + "': no type");
  if (type == NC_CHAR || type == NC_STRING || type > NC_STRING)
    fail("variable '" + var + "' is not numeric");
  std::vector<std::size_t> len;
  std::size_t n = 1;
  for (const std::string& d : have) {
    len.push_back(dimension(d));
    if (len.back() != 0 && n > max_values_ / len.back())
      fail("variable '" + var + "' " + joined(have) + " holds more than " +
           std::to_string(max_values_) + " values");
    n *= len.back();
  }
  if (n > max_values_)
    fail("variable '" + var + "' holds more than " + std::to_string(max_values_) + " values");
  std::vector<double> out(n);
  if (n == 0) return out;
  const int rc = nc_get_var_double(ncid_, v, out.data());
  if (rc != NC_NOERR) fail("variable '" + var + "': cannot read: " + nc_strerror(rc));
  if (!transposed) return out;
  std::vector<double> t(n);
  const std::size_t rows = len[0], cols = len[1];  // stored rows x cols
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) t[c * rows + r] = out[r * cols + c];
  return t;
}

std::string NetcdfInput::textAttribute(const std::string& var, const std::string& att) const {
  const int v = varId(var);
  nc_type type;
  std::size_t len = 0;
  if (nc_inq_att(ncid_, v, att.c_str(), &type, &len) != NC_NOERR) return "";
  const std::string where = var.empty() ? "global attribute '" + att + "'"
                                        : "attribute '" + var + ":" + att + "'";
  if (type != NC_CHAR) fail(where + " is not text");
  if (len > 65536) fail(where + " is longer than 65536 characters");
  std::string s(len, '\0');
  if (len && nc_get_att_text(ncid_, v, att.c_str(), &s[0]) != NC_NOERR)
    fail(where + ": cannot read");
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

bool NetcdfInput::numberAttribute(const std::string& var, const std::string& att,
                                  double* value) const {
  const int v = varId(var);
  nc_type type;
  std::size_t len = 0;
  if (nc_inq_att(ncid_, v, att.c_str(), &type, &len) != NC_NOERR) return false;
  const std::string where = var.empty() ? "global attribute '" + att + "'"
                                        : "attribute '" + var + ":" + att + "'";
  if (type == NC_CHAR || type == NC_STRING || type > NC_STRING || len == 0)
    fail(where + " is not a number");
  if (len > 65536) fail(where + " has more than 65536 values");
  std::vector<double> vals(len);
  if (nc_get_att_double(ncid_, v, att.c_str(), vals.data()) != NC_NOERR)
    fail(where + ": cannot read");
  *value = vals[0];
  return true;
}

void scaleVelocityToMetersPerSecond(const NetcdfInput& f, const std::string& var,
                                    std::vector<double>* values) {
  double scale = 1;
  try {
    scale = velocityUnitsToMetersPerSecond(f.textAttribute(var, "units"), 1.0);
  } catch (const std::invalid_argument& e) {
    f.fail("variable '" + var + "': " + e.what());
  }
  for (double& x : *values) x *= scale;
}

std::runtime_error netcdfWriteError(const std::string& path, const std::exception& e) {
  const std::string m = e.what();
  return std::runtime_error(path + ": cannot write netCDF: " + m.substr(0, m.find('\n')) +
                            fullDiskHint(path));
}

}  // namespace compasscal
