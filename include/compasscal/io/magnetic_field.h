// compasscal: the Earth's main field at a station (GeographicLib MagneticModel).
#pragma once

#include <memory>
#include <string>

namespace compasscal {

/// The Earth's field at sea level: declination (deg, east positive),
/// horizontal intensity H (nT), inclination (deg, down positive).
struct MagneticElements {
  double declination_deg;
  double horizontal_nT;
  double inclination_deg;
  double total_nT;
};

/// A GeographicLib magnetic model (e.g. "igrf13", "igrf14", "wmm2020") loaded
/// from a folder holding NAME.wmm and NAME.wmm.cof.  An empty folder means
/// GeographicLib's default (GEOGRAPHICLIB_MAGNETIC_PATH or its install path;
/// users run `geographiclib-get-magnetic igrf13` once).
class MagneticField {
 public:
  /// Throws std::runtime_error naming the model and folder when it is missing.
  MagneticField(const std::string& model_name, const std::string& folder);
  ~MagneticField();
  MagneticField(const MagneticField&) = delete;
  MagneticField& operator=(const MagneticField&) = delete;

  /// Elements at UTC time t (s since 1970), latitude (deg, [-90, 90]),
  /// longitude (deg), height 0 m.  Throws std::out_of_range when t lies
  /// outside the model's validity (with a message naming both), and when
  /// the total field there lies outside 15000-75000 nT (not the Earth's:
  /// a model whose coefficients are 0), naming the model, place and values.
  MagneticElements at(double t, double lat_deg, double lon_deg) const;

  const std::string& name() const { return name_; }
  /// The name, and the file's own Name and Description when that differs.
  std::string label() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
};

}  // namespace compasscal
