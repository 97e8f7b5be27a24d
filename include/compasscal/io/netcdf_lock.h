// compasscal: netCDF-C, and HDF5 beneath it and beneath matio's v7.3 files,
// are not thread-safe as Debian builds them, and HDF5's automatic error
// printing (which netCDF-C switches off only in the thread that first uses
// it) is set per thread.  Every use of these libraries in the library holds
// a NetcdfLock: one process-wide lock, and HDF5's printing off in the
// calling thread (errors still come back as return codes and exceptions).
// So stations and cruises can be processed in parallel, their reads and
// writes through these libraries in turn.
#pragma once

#include <mutex>

namespace compasscal {

class NetcdfLock {
 public:
  NetcdfLock();
  NetcdfLock(const NetcdfLock&) = delete;
  NetcdfLock& operator=(const NetcdfLock&) = delete;

 private:
  std::lock_guard<std::mutex> lock_;
};

}  // namespace compasscal
