// compasscal: a netCDF file built in memory and written whole or not at
// all.  netCDF-C++ closes a file in its destructor and, when that close
// fails (a full disk), only prints the error and leaves HDF5 holding the
// file, which then crashed the process at exit; a file whose last write
// failed was committed as if whole.  Built in memory (nc_create_mem), the
// dataset's close cannot fail on the disk, and its bytes go to the disk
// through writeFileAtomically, whose failure is an error naming the file
// (docs/design.md §13).
#pragma once

#include <netcdf>
#include <string>

#include "compasscal/io/netcdf_format.h"

namespace compasscal {

class NetcdfOutput {
 public:
  /// A new, empty dataset in memory that commit() writes to path; format
  /// netCDF-4 or classic (64-bit offset).  Throws std::runtime_error
  /// naming path.  The caller holds a NetcdfLock for the object's life.
  NetcdfOutput(const std::string& path, NetcdfFormat format);
  /// Without commit(): the dataset discarded, path untouched.
  ~NetcdfOutput();
  NetcdfOutput(const NetcdfOutput&) = delete;
  NetcdfOutput& operator=(const NetcdfOutput&) = delete;

  /// The dataset's root group, to add dimensions, variables and attributes.
  netCDF::NcGroup& root() { return root_; }
  /// Close the dataset and write it to path (a temporary file beside it,
  /// then a rename).  Throws std::runtime_error naming path.
  void commit();

 private:
  std::string path_;
  int ncid_ = -1;
  netCDF::NcGroup root_;
};

}  // namespace compasscal
