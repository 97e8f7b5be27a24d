// Test helpers for the PD0 tests: shared data paths, netCDF reading, temp dirs.
#pragma once

#include <netcdf.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "compasscal/io/pd0_layout.h"

namespace pd0test {

/// The shared data folder, relative to the source dir.
inline std::string dataDir() { return std::string(COMPASSCAL_SOURCE_DIR) + "/../shared/data"; }

inline bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

/// A netCDF variable read as doubles (fill / huge values -> NaN).
struct NcArray {
  std::vector<double> data;
  std::vector<std::size_t> shape;
};

inline NcArray readNc(const std::string& path, const std::string& name) {
  int nc = -1;
  if (nc_open(path.c_str(), NC_NOWRITE, &nc) != NC_NOERR)
    throw std::runtime_error("cannot open " + path);
  int var = -1;
  if (nc_inq_varid(nc, name.c_str(), &var) != NC_NOERR) {
    nc_close(nc);
    throw std::runtime_error(path + ": no variable " + name);
  }
  int ndims = 0;
  nc_inq_varndims(nc, var, &ndims);
  std::vector<int> dims(static_cast<std::size_t>(ndims));
  nc_inq_vardimid(nc, var, dims.data());
  NcArray out;
  std::size_t n = 1;
  for (int d : dims) {
    std::size_t len = 0;
    nc_inq_dimlen(nc, d, &len);
    out.shape.push_back(len);
    n *= len;
  }
  out.data.resize(n);
  const int st = nc_get_var_double(nc, var, out.data.data());
  nc_close(nc);
  if (st != NC_NOERR) throw std::runtime_error(path + ": cannot read " + name);
  for (double& x : out.data)
    if (!std::isfinite(x) || std::fabs(x) > 1e14) x = NAN;
  return out;
}

/// Comparison of two arrays: max |a - b| over values finite in both, and the
/// number of places where exactly one is NaN.
struct Diff {
  double max_abs = 0;
  std::size_t nan_mismatch = 0;
  std::size_t compared = 0;
  void add(double a, double b) {
    const bool fa = std::isfinite(a), fb = std::isfinite(b);
    if (fa != fb) {
      ++nan_mismatch;
      return;
    }
    if (!fa) return;
    ++compared;
    const double d = std::fabs(a - b);
    if (d > max_abs) max_abs = d;
  }
};

inline std::vector<unsigned char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
}

inline void writeBytes(const std::string& path, const std::vector<unsigned char>& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// A fresh temporary directory, removed with its files on destruction.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base ? base : "/tmp") + "/compasscal_pd0_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
    path_ = buf.data();
  }
  ~TempDir() {
    for (const std::string& f : files_) ::unlink(f.c_str());
    ::rmdir(path_.c_str());
  }
  std::string file(const std::string& name) {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

/// Edit the data type `id` (its first block) of the ensemble at byte offset
/// p of a PD0 buffer (edit(block) gets the block's first byte, its id) and
/// mend the ensemble's checksum.
template <typename Edit>
void editDataType(std::vector<std::uint8_t>* b, std::size_t p, std::uint16_t id, Edit edit) {
  namespace pd0 = compasscal::pd0;
  std::uint8_t* e = b->data() + p;
  const std::size_t nbytes = pd0::u16(e + pd0::Header::kByteCount);
  std::size_t at = 0;
  for (std::size_t i = 0; i < e[pd0::Header::kDataTypes] && at == 0; ++i) {
    const std::size_t o = pd0::u16(e + pd0::Header::kOffsets + 2 * i);
    if (pd0::u16(e + o) == id) at = o;
  }
  if (at == 0) throw std::runtime_error("no data type " + std::to_string(id) + " in the ensemble");
  edit(e + at);
  const unsigned sum = pd0::checksum(e, nbytes);
  e[nbytes] = static_cast<std::uint8_t>(sum & 0xFF);
  e[nbytes + 1] = static_cast<std::uint8_t>(sum >> 8);
}

/// Edit the fixed leader of the ensemble at byte offset p (editDataType).
template <typename Edit>
void editFixedLeader(std::vector<std::uint8_t>* b, std::size_t p, Edit edit) {
  editDataType(b, p, compasscal::pd0::kFixedLeaderId, edit);
}

/// Set the EX byte (coordinate transformation) of the ensemble at byte
/// offset p of a PD0 buffer to `ex` (a function of its value), and mend
/// its checksum.
template <typename NewValue>
void setCoordinateTransform(std::vector<std::uint8_t>* b, std::size_t p, NewValue ex) {
  editFixedLeader(b, p, [&ex](std::uint8_t* f) {
    std::uint8_t& byte = f[compasscal::pd0::FixedLeader::kCoordTransform];
    byte = static_cast<std::uint8_t>(ex(byte));
  });
}

/// Give every ensemble of a PD0 buffer (decoded as `f`) the beam angle `deg`
/// through the system configuration's "other" code (MSB bits 0..1 = 3) and
/// the fixed leader's beam-angle byte 58.
template <typename File>
void setOtherBeamAngle(std::vector<std::uint8_t>* b, const File& f, std::uint8_t deg) {
  namespace pd0 = compasscal::pd0;
  for (const auto& e : f.ensembles)
    editFixedLeader(b, e.byte_offset, [deg](std::uint8_t* fl) {
      fl[pd0::FixedLeader::kSystemConfig + 1] |= 0x03;
      fl[pd0::FixedLeader::kBeamAngle] = deg;
    });
}

/// Flip the EX byte's "tilts used" bit (a configuration change).
inline void flipCoordinateTransform(std::vector<std::uint8_t>* b, std::size_t p) {
  setCoordinateTransform(b, p, [](unsigned ex) { return ex ^ 0x04u; });
}

/// The ensembles of a PD0 buffer (decoded as `f`) rebuilt without the data
/// type `id` (e.g. correlation 0x0200, as RDI's WD command can leave it
/// out): header offsets and byte count moved, checksums recomputed.
template <typename File>
std::vector<std::uint8_t> withoutDataType(const std::vector<std::uint8_t>& b, const File& f,
                                          std::uint16_t id) {
  namespace pd0 = compasscal::pd0;
  using H = pd0::Header;
  std::vector<std::uint8_t> out;
  for (const auto& ens : f.ensembles) {
    const std::uint8_t* e = b.data() + ens.byte_offset;
    const std::size_t nbytes = pd0::u16(e + H::kByteCount), n = e[H::kDataTypes];
    std::vector<std::size_t> offs;
    for (std::size_t i = 0; i < n; ++i) offs.push_back(pd0::u16(e + H::kOffsets + 2 * i));
    std::vector<std::vector<std::uint8_t>> kept;  // the other blocks, in header order
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t end = nbytes;
      for (std::size_t o : offs)
        if (o > offs[i] && o < end) end = o;
      if (pd0::u16(e + offs[i]) != id) kept.emplace_back(e + offs[i], e + end);
    }
    std::vector<std::uint8_t> r(e, e + H::kOffsets + 2 * kept.size());
    r[H::kDataTypes] = static_cast<std::uint8_t>(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
      pd0::put16(r.data() + H::kOffsets + 2 * i, static_cast<unsigned>(r.size()));
      r.insert(r.end(), kept[i].begin(), kept[i].end());
    }
    pd0::put16(r.data() + H::kByteCount, static_cast<unsigned>(r.size()));
    const unsigned sum = pd0::checksum(r.data(), r.size());
    r.push_back(static_cast<std::uint8_t>(sum & 0xFF));
    r.push_back(static_cast<std::uint8_t>(sum >> 8));
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

}  // namespace pd0test

#define PD0_REQUIRE_DATA(rel)                                                        \
  const std::string data_path = pd0test::dataDir() + "/" + (rel);                    \
  if (!pd0test::exists(data_path))                                                   \
  GTEST_SKIP() << "shared test data absent: " << data_path                           \
               << " (tests read ../shared/data relative to the source dir)"
