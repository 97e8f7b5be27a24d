// compasscal: netCDF-C, and HDF5 beneath it and beneath matio's v7.3 files,
// are not thread-safe as Debian builds them.  Every use of them in the
// library holds this one lock, so that stations and cruises can be processed
// in parallel (the file reads and writes through these libraries in turn).
#pragma once

#include <mutex>

namespace compasscal {

/// The process-wide lock around every netCDF, HDF5 and matio call.
std::mutex& netcdfLibraryMutex();

}  // namespace compasscal
