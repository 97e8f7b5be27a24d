// compasscal: a netCDF file opened for reading, with the checks every reader
// of ours needs (docs/design.md §13): each variable's
// dimensions by name, its type, its units attribute, and a bound on its size,
// so that no file can make a reader index past a buffer or allocate without
// bound.  Files come from a path or from bytes in memory (nc_open_mem; the
// fuzz targets use that).  An open file holds the process-wide netCDF lock
// (io/netcdf_lock.h) until it is destroyed.  Errors are std::runtime_error "FILE: variable 'x':
// problem".
#pragma once

#include <cstddef>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace compasscal {

class NetcdfLock;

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
  NetcdfInput(std::unique_ptr<NetcdfLock> lock, int ncid, std::string name,
              std::size_t max_values);
  int varId(const std::string& var) const;
  std::unique_ptr<NetcdfLock> lock_;  ///< held while the file is open
  int ncid_ = -1;
  std::string name_;
  std::size_t max_values_;
};

/// values (of variable var of f, as read()) into m/s by the variable's
/// units attribute (velocity_units.h; no attribute: m/s); fails naming the
/// variable when the units are not a velocity.
void scaleVelocityToMetersPerSecond(const NetcdfInput& f, const std::string& var,
                                    std::vector<double>* values);

/// The error of a netCDF write to path that failed with e: "PATH: cannot
/// write netCDF: " and the library's first line (netCDF-C++ adds "file:
/// ncFile.cpp line:158", which says nothing to a user), with fullDiskHint.
std::runtime_error netcdfWriteError(const std::string& path, const std::exception& e);

}  // namespace compasscal
