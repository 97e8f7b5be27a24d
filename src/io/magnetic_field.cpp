#include "compasscal/io/magnetic_field.h"

#include <GeographicLib/MagneticModel.hpp>
#include <cmath>
#include <stdexcept>

#include "compasscal/core/conventions.h"

namespace compasscal {

struct MagneticField::Impl {
  std::unique_ptr<GeographicLib::MagneticModel> model;
};

MagneticField::MagneticField(const std::string& model_name,
                             const std::string& folder)
    : impl_(std::make_unique<Impl>()), name_(model_name) {
  try {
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

MagneticElements MagneticField::at(double t, double lat, double lon) const {
  const double year = decimalYear(t);
  const auto& m = *impl_->model;
  if (year < m.MinTime() - 1e-9 || year > m.MaxTime() + 1e-9) {
    throw std::out_of_range("time " + isoTime(t) + " is outside magnetic model " +
                            name_ + " (" + std::to_string(m.MinTime()) + "-" +
                            std::to_string(m.MaxTime()) + ")");
  }
  double bx, by, bz;
  m(year, lat, lon, 0.0, bx, by, bz);
  double H, F, D, I;
  GeographicLib::MagneticModel::FieldComponents(bx, by, bz, H, F, D, I);
  return {D, H, I, F};
}

}  // namespace compasscal
