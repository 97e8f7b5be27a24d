// compasscal: a netCDF file built in memory (see netcdf_output.h).
#include "compasscal/io/netcdf_output.h"

#include <netcdf.h>
#include <netcdf_mem.h>

#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/netcdf_header_check.h"

namespace compasscal {

namespace {

/// Room the in-memory dataset starts with, bytes: none, it grows as it is
/// written (a classic dataset's image is as long as this when that is more
/// than the data need).
constexpr std::size_t kInitialBytes = 0;

std::runtime_error netcdfError(const std::string& path, const char* what, int status) {
  return std::runtime_error(path + ": cannot write netCDF: " + what + ": " + nc_strerror(status));
}

}  // namespace

NetcdfOutput::NetcdfOutput(const std::string& path, NetcdfFormat format) : path_(path) {
  const int mode = format == NetcdfFormat::kClassic ? NC_64BIT_OFFSET : NC_NETCDF4;
  const int status = nc_create_mem(path.c_str(), mode, kInitialBytes, &ncid_);
  if (status != NC_NOERR) {
    ncid_ = -1;
    throw netcdfError(path, "creating the dataset in memory", status);
  }
  root_ = netCDF::NcGroup(ncid_);
}

NetcdfOutput::~NetcdfOutput() {
  if (ncid_ < 0) return;
  NC_memio memory{};
  if (nc_close_memio(ncid_, &memory) == NC_NOERR) std::free(memory.memory);
}

void NetcdfOutput::commit() {
  if (ncid_ < 0) throw std::logic_error(path_ + ": NetcdfOutput committed twice");
  NC_memio memory{};
  const int status = nc_close_memio(ncid_, &memory);
  ncid_ = -1;
  if (status != NC_NOERR) throw netcdfError(path_, "closing the dataset in memory", status);
  // (HDF5's core driver leaves the image padded to its 64 kB steps: cut at
  // the end the superblock records, as a file written to disk ends)
  const auto* bytes = static_cast<const std::uint8_t*>(memory.memory);
  const std::size_t size = hdf5EndOfFile(bytes, memory.size);
  try {
    writeFileAtomically(path_, bytes, size);
  } catch (...) {
    std::free(memory.memory);
    throw;
  }
  std::free(memory.memory);
}

}  // namespace compasscal
