// compasscal: a netCDF file opened for reading, with the checks every reader
// of ours needs (docs/design.md, "Hostile inputs"): each variable's
// dimensions by name, its type, its units attribute, and a bound on its size,
// so that no file can make a reader index past a buffer or allocate without
// bound.  Files come from a path or from bytes in memory (nc_open_mem; the
// fuzz targets use that).  Errors are std::runtime_error "FILE: variable 'x':
// problem".
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace compasscal {

class NetcdfInput {
 public:
  /// Open the file at path (any netCDF format the library reads).
  static NetcdfInput open(const std::string& path);
  /// Open size bytes at data as a netCDF file called name in messages.  The
  /// bytes must outlive the object.  A variable read from memory may hold
  /// at most max(2^20, 64 * size) values (a compressed file can expand, but
  /// not without bound).
  static NetcdfInput fromMemory(const std::string& name, const void* data, std::size_t size);
  ~NetcdfInput();
  NetcdfInput(NetcdfInput&& other) noexcept;
  NetcdfInput(const NetcdfInput&) = delete;
  NetcdfInput& operator=(const NetcdfInput&) = delete;
  NetcdfInput& operator=(NetcdfInput&&) = delete;

  const std::string& name() const { return name_; }
  bool hasDimension(const std::string& dim) const;
  /// Length of a dimension; throws naming the file when it is absent.
  std::size_t dimension(const std::string& dim) const;
  bool hasVariable(const std::string& var) const;
  /// Names of a variable's dimensions in storage order (throws when absent).
  std::vector<std::string> dimensionsOf(const std::string& var) const;

  /// A numeric variable's values as double, in the order of dims (outer
  /// first).  The variable must have exactly these dimensions; a 2-D
  /// variable stored in the reverse order (transposed) is transposed on
  /// reading.  Anything else — another shape, a text variable, more values
  /// than the size bound — throws naming the file, the variable, its
  /// dimensions and the expected ones.
  std::vector<double> read(const std::string& var, const std::vector<std::string>& dims) const;
  /// A text attribute of a variable ("" for a global attribute); "" when absent.
  /// Throws when the attribute exists but is not text.
  std::string textAttribute(const std::string& var, const std::string& att) const;
  /// A numeric attribute's first value; false when absent.  Throws when it
  /// exists but is not numeric.
  bool numberAttribute(const std::string& var, const std::string& att, double* value) const;

  /// Throw std::runtime_error "NAME: what".
  [[noreturn]] void fail(const std::string& what) const;

 private:
  NetcdfInput(int ncid, std::string name, std::size_t max_values);
  int varId(const std::string& var) const;
  int ncid_ = -1;
  std::string name_;
  std::size_t max_values_;
};

/// Factor that converts a velocity with this units attribute to m/s:
/// 1 for m/s ("m/s", "m s-1", "meter second-1", "meters/second", "m/sec"),
/// 0.01 for cm/s, 0.001 for mm/s (the same spellings); fallback when units
/// is empty; throws std::invalid_argument naming the units otherwise.
double velocityUnitsToMetersPerSecond(const std::string& units, double fallback);

/// Refuse velocities whose magnitudes no ocean current or ADCP has: throws
/// std::runtime_error "WHAT: ..." when the median speed sqrt(u^2 + v^2) over
/// the finite pairs exceeds max_median_m_s, or any |u|, |v| exceeds
/// max_abs_m_s (naming the index and value: an undeclared fill value or the
/// wrong units), or (min_median_m_s > 0, at least 20 pairs) the median is
/// below min_median_m_s (m/s read as cm/s).  u and v in m/s, same length.
void checkVelocityMagnitudes(const std::vector<double>& u, const std::vector<double>& v,
                             const std::string& what, double max_median_m_s,
                             double max_abs_m_s, double min_median_m_s);

}  // namespace compasscal
