#include "compasscal/io/netcdf_lock.h"

namespace compasscal {

std::mutex& netcdfLibraryMutex() {
  static std::mutex m;
  return m;
}

}  // namespace compasscal
