#include "compasscal/io/magnetic_field.h"

#include "compasscal/core/geodesy.h"

#include <GeographicLib/MagneticModel.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "compasscal/core/conventions.h"
#include "compasscal/io/bounded_file.h"

namespace compasscal {

namespace {

/// The largest degree a coefficient block may give: EMM2017, the largest
/// published model, is of degree 790.
constexpr std::int64_t kMaxDegree = 5000;

/// Refuse a coefficient file (NAME.wmm.cof) whose blocks do not fit in it:
/// GeographicLib reads each block's degree N and order M and allocates
/// its coefficients before it finds the bytes missing (N = M = 40000 from
/// a 28 kB file asks for 6.4 GB), so each block's size is checked against
/// the bytes left first.  Format (GeographicLib, "magnetic models"): an
/// 8-byte ID, then blocks of N, M (int32, little-endian) and
/// (M+1)(2N-M+2)/2 cosine and that less N+1 sine coefficients (doubles),
/// to the end of the file (N = M = -1: an empty block).  A file that cannot be opened is left to
/// GeographicLib to report.
void checkCoefficientFile(const std::string& path) {
  const std::string not_regular = notARegularFile(path);  // a FIFO would keep a reader waiting
  if (!not_regular.empty() && not_regular != "file not found")
    throw std::runtime_error(path + ": " + not_regular);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return;
  const std::int64_t size = in.tellg();
  in.seekg(8);
  std::int64_t off = 8;
  for (int block = 0; off < size; ++block) {
    unsigned char b[8];
    if (size - off < 8 || !in.read(reinterpret_cast<char*>(b), 8))
      throw std::runtime_error(path + ": coefficient block " + std::to_string(block) +
                               " at byte " + std::to_string(off) + " is cut short");
    auto i32 = [](const unsigned char* p) {
      return static_cast<std::int32_t>(std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 |
                                       std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24);
    };
    const std::int64_t N = i32(b), M = i32(b + 4);
    // (N = M = -1: an empty block; any other order below 0 would make the
    // sine count negative and the walk go back, for ever)
    const bool empty = N == -1 && M == -1;
    if (!empty && !(M >= 0 && M <= N && N <= kMaxDegree))
      throw std::runtime_error(path + ": coefficient block " + std::to_string(block) +
                               " at byte " + std::to_string(off) + " gives degree " +
                               std::to_string(N) + " and order " + std::to_string(M) +
                               " (a model has 0 <= order <= degree <= 5000)");
    const std::int64_t cosines = empty ? 0 : (M + 1) * (2 * N - M + 2) / 2;
    const std::int64_t bytes = empty ? 0 : 8 * (cosines + cosines - (N + 1));
    off += 8;
    if (bytes > size - off)
      throw std::runtime_error(path + ": coefficient block " + std::to_string(block) +
                               " (degree " + std::to_string(N) + ", order " + std::to_string(M) +
                               ") needs " + std::to_string(bytes) + " bytes from byte " +
                               std::to_string(off) + ", the file has " +
                               std::to_string(size - off));
    off += bytes;
    in.seekg(off);
  }
}

}  // namespace

struct MagneticField::Impl {
  std::unique_ptr<GeographicLib::MagneticModel> model;
};

MagneticField::MagneticField(const std::string& model_name,
                             const std::string& folder)
    : impl_(std::make_unique<Impl>()), name_(model_name) {
  try {
    const std::string dir =
        folder.empty() ? GeographicLib::MagneticModel::DefaultMagneticPath() : folder;
    checkCoefficientFile(dir + "/" + model_name + ".wmm.cof");
    impl_->model =
        std::make_unique<GeographicLib::MagneticModel>(model_name, folder);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load magnetic model '" + model_name +
                             "' from '" +
                             (folder.empty() ? std::string("(default path)")
                                             : folder) +
                             "': " + e.what() +
                             " (install it with `geographiclib-get-magnetic " +
                             model_name + "` or set magnetic.model_path)");
  }
}

MagneticField::~MagneticField() = default;

/// The model as the config names it and, when the file's own Name differs
/// (a WMM2020 file renamed igrf13), what the file says it is.
std::string MagneticField::label() const {
  const auto& m = *impl_->model;
  if (m.MagneticModelName() == name_) return name_;
  return name_ + " (" + m.MagneticFile() + " names itself " + m.MagneticModelName() +
         (m.Description().empty() ? std::string() : ", " + m.Description()) + ")";
}

namespace {

/// The geomagnetic total intensity at the Earth's surface lies between
/// about 22 000 nT (the South Atlantic anomaly) and 67 000 nT (near the
/// south magnetic pole); a margin of 7 000-8 000 nT either side leaves
/// room for secular change over the models' centuries while refusing a
/// model that cannot be the Earth's (all coefficients 0: F = 0).
constexpr double kMinTotalField_nT = 15000;
constexpr double kMaxTotalField_nT = 75000;

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

MagneticElements MagneticField::at(double t, double lat, double lon) const {
  const double year = decimalYear(t);
  const auto& m = *impl_->model;
  if (year < m.MinTime() - 1e-9 || year > m.MaxTime() + 1e-9) {
    throw std::out_of_range("time " + isoTime(t) + " is outside magnetic model " +
                            label() + " (" + std::to_string(m.MinTime()) + "-" +
                            std::to_string(m.MaxTime()) + ")");
  }
  double bx, by, bz;
  m(year, lat, lon, 0.0, bx, by, bz);
  double H, F, D, I;
  GeographicLib::MagneticModel::FieldComponents(bx, by, bz, H, F, D, I);
  if (!(F >= kMinTotalField_nT && F <= kMaxTotalField_nT))
    throw std::out_of_range("magnetic model " + label() + " gives a total field of " +
                            fixed(F, 0) + " nT (horizontal " + fixed(H, 0) + " nT, declination " +
                            fixed(D, 2) + " deg) at " + positionText(lat, lon) + " on " + isoTime(t) +
                            ": the Earth's surface field is 22000-67000 nT, so this is not a "
                            "model of it (coefficients in " + m.MagneticFile() + ".cof)");
  return {D, H, I, F};
}

}  // namespace compasscal
