#include "compasscal/io/netcdf_lock.h"

#include <hdf5.h>

namespace compasscal {

namespace {
std::mutex& netcdfLibraryMutex() {
  static std::mutex m;
  return m;
}
}  // namespace

NetcdfLock::NetcdfLock() : lock_(netcdfLibraryMutex()) {
  thread_local bool silenced = false;
  if (!silenced) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    silenced = true;
  }
}

}  // namespace compasscal
