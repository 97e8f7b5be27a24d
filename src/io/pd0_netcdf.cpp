// compasscal: PD0 -> netCDF-4 (see pd0_netcdf.h).
#include "compasscal/io/pd0_netcdf.h"
#include "compasscal/io/netcdf_lock.h"
#include "compasscal/io/netcdf_output.h"

#include <cstdio>
#include <cstdint>
#include <limits>
#include <netcdf>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/io/rdi_transform.h"

namespace compasscal {

namespace {

using netCDF::NcDim;
using netCDF::NcGroup;
using netCDF::NcVar;

std::string bits8(unsigned v) {
  std::string s(8, '0');
  for (int i = 0; i < 8; ++i) {
    if (v & (1u << (7 - i))) s[static_cast<std::size_t>(i)] = '1';
  }
  return s;
}

NcVar addFloat(NcGroup& nc, const std::string& name, const std::vector<NcDim>& dims,
               const std::vector<float>& data, const std::string& units,
               const std::string& long_name) {
  NcVar v = nc.addVar(name, netCDF::ncFloat, dims);
  const float fill = std::numeric_limits<float>::quiet_NaN();
  v.setFill(true, fill);
  v.putAtt("units", units);
  v.putAtt("long_name", long_name);
  v.putVar(data.data());
  return v;
}

// Per-ensemble scalar as float.
template <class F>
std::vector<float> perEnsemble(const Pd0File& f, F get) {
  std::vector<float> out;
  out.reserve(f.ensembles.size());
  for (const Pd0Ensemble& e : f.ensembles) out.push_back(static_cast<float>(get(e)));
  return out;
}

// (dir, range, time) layout of ensembles x cells x 4 values.
std::vector<float> dirRangeTime(const Pd0Velocities& v) {
  const std::size_t nj = v.ensembles, nc = v.cells;
  std::vector<float> out(4 * nc * nj);
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t c = 0; c < nc; ++c)
      for (std::size_t j = 0; j < nj; ++j)
        out[(k * nc + c) * nj + j] = static_cast<float>(v.at(j, c, k));
  return out;
}

std::vector<float> dirTime(const Pd0Velocities& v) {
  const std::size_t nj = v.ensembles;
  std::vector<float> out(4 * nj);
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < nj; ++j) out[k * nj + j] = static_cast<float>(v.bt[j * 4 + k]);
  return out;
}

struct Pd0Dims {
  NcDim time, range, beam, dir;
};

/// The coordinate variables: time, range, beam.
void writeAxes(const Pd0File& f, NcGroup& nc, const Pd0Dims& d) {
  const Pd0Config& cfg = f.config;
  std::vector<double> t;
  for (const Pd0Ensemble& e : f.ensembles) t.push_back(e.time);
  NcVar tv = nc.addVar("time", netCDF::ncDouble, d.time);
  tv.setFill(true, std::numeric_limits<double>::quiet_NaN());
  tv.putAtt("units", "seconds since 1970-01-01");
  tv.putAtt("calendar", "proleptic_gregorian");
  tv.putAtt("standard_name", "time");
  tv.putVar(t.data());
  std::vector<float> r;
  for (int c = 0; c < cfg.cells; ++c) r.push_back(static_cast<float>(cfg.cellDistance(c)));
  NcVar rv = addFloat(nc, "range", {d.range}, r, "m", "Profile Range");
  rv.putAtt("description", "Distance to the center of each depth bin");
  std::vector<int> b;
  for (int k = 0; k < cfg.beams; ++k) b.push_back(k + 1);
  NcVar bv = nc.addVar("beam", netCDF::ncInt, d.beam);
  bv.putVar(b.data());
}

/// Ensemble number, attitude flag and the per-ensemble sensors.
void writeEnsembleScalars(const Pd0File& f, NcGroup& nc, const NcDim& dt) {
  std::vector<unsigned> num;
  std::vector<signed char> ok;
  for (const Pd0Ensemble& e : f.ensembles) {
    num.push_back(e.number);
    ok.push_back(e.attitude_ok ? 1 : 0);
  }
  NcVar v = nc.addVar("number", netCDF::ncUint, dt);
  v.putAtt("long_name", "Ensemble Number");
  v.putVar(num.data());
  NcVar a = nc.addVar("attitude_ok", netCDF::ncByte, dt);
  a.putAtt("long_name", "1 = |pitch|, |roll| <= 90 deg and heading in [0, 360]");
  a.putVar(ok.data());
  struct Sensor {
    const char* name;
    double Pd0Ensemble::*field;
    const char* units;
    const char* long_name;
  };
  const Sensor sensors[] = {
      {"heading", &Pd0Ensemble::heading_deg, "degree", "Heading"},
      {"pitch", &Pd0Ensemble::pitch_deg, "degree", "Pitch"},
      {"roll", &Pd0Ensemble::roll_deg, "degree", "Roll"},
      {"temp", &Pd0Ensemble::temperature_c, "degree_C", "Temperature"},
      {"salinity", &Pd0Ensemble::salinity_ppt, "psu", "Salinity"},
      {"c_sound", &Pd0Ensemble::sound_speed_m_s, "m s-1", "Speed of Sound"},
      {"depth", &Pd0Ensemble::depth_m, "m", "Depth"},
      {"pressure", &Pd0Ensemble::pressure_dbar, "dbar", "Pressure"}};
  for (const Sensor& s : sensors)
    addFloat(nc, s.name, {dt}, perEnsemble(f, [&](const Pd0Ensemble& e) { return e.*s.field; }),
             s.units, s.long_name);
}

/// Echo intensity, correlation and percent good: (beam, range, time) bytes.
void writeBeamBytes(const Pd0File& f, NcGroup& nc, const Pd0Dims& d) {
  const std::size_t nj = f.ensembles.size();
  const std::size_t ncells = static_cast<std::size_t>(f.config.cells);
  const std::size_t nb = static_cast<std::size_t>(f.config.beams);
  for (int which = 0; which < 3; ++which) {
    const char* name = which == 0 ? "amp" : which == 1 ? "corr" : "prcnt_gd";
    std::vector<std::uint8_t> out(nb * ncells * nj);
    for (std::size_t j = 0; j < nj; ++j) {
      const Pd0Ensemble& e = f.ensembles[j];
      const std::vector<std::uint8_t>& src =
          which == 0 ? e.echo_intensity : which == 1 ? e.correlation : e.percent_good;
      for (std::size_t c = 0; c < ncells; ++c)
        for (std::size_t k = 0; k < nb; ++k) out[(k * ncells + c) * nj + j] = src[c * nb + k];
    }
    NcVar v = nc.addVar(name, netCDF::ncUbyte, {d.beam, d.range, d.time});
    v.putAtt("units", which == 2 ? "%" : "1");
    v.putVar(out.data());
  }
}

/// Bottom-track range and velocities (recorded frame, and earth if known).
void writeBottomTrack(const Pd0File& f, NcGroup& nc, const Pd0Dims& d, const Pd0Velocities& rec,
                      const Pd0Velocities* earth) {
  const std::size_t nj = f.ensembles.size();
  std::vector<float> dist(4 * nj);
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t j = 0; j < nj; ++j)
      dist[k * nj + j] = f.ensembles[j].has_bottom_track
                             ? static_cast<float>(f.ensembles[j].bt_range_m[k])
                             : std::numeric_limits<float>::quiet_NaN();
  NcDim d4 = f.config.beams == 4 ? d.beam : nc.addDim("bt_beam", 4);
  addFloat(nc, "dist_bt", {d4, d.time}, dist, "m", "Bottom Track Measured Depth");
  NcVar v = addFloat(nc, "vel_bt", {d.dir, d.time}, dirTime(rec), "m s-1",
                     "Platform Velocity from Bottom Track");
  v.putAtt("ref_frame", coordinatesName(f.config.coordinates));
  if (earth)
    addFloat(nc, "vel_bt_earth", {d.dir, d.time}, dirTime(*earth), "m s-1",
             "Bottom Track Velocity, earth frame (east, north, up, error)");
}

/// Water velocities (recorded frame, earth if the transform applies), the
/// beam bytes and the bottom track.
void writeProfiles(const Pd0File& f, NcGroup& nc, const Pd0Dims& d) {
  const Pd0Velocities rec = recordedVelocities(f);
  NcVar v = addFloat(nc, "vel", {d.dir, d.range, d.time}, dirRangeTime(rec), "m s-1",
                     "Water Velocity");
  v.putAtt("ref_frame", coordinatesName(f.config.coordinates));
  bool any_bt = false;
  for (const Pd0Ensemble& e : f.ensembles) any_bt = any_bt || e.has_bottom_track;
  bool have_earth = false;
  Pd0Velocities earth;
  try {
    earth = toEarthVelocities(f);
    have_earth = true;
  } catch (const Pd0Error&) {
    have_earth = false;  // e.g. fewer than 4 beams: recorded frame only
  }
  if (have_earth) {
    NcVar e = addFloat(nc, "vel_earth", {d.dir, d.range, d.time}, dirRangeTime(earth), "m s-1",
                       "Water Velocity, earth frame (east, north, up, error)");
    e.putAtt("ref_frame", "earth");
  }
  writeBeamBytes(f, nc, d);
  if (any_bt) writeBottomTrack(f, nc, d, rec, have_earth ? &earth : nullptr);
}

/// The instrument's configuration and the decoder's report.
void writeGlobalAttributes(const Pd0File& f, NcGroup& nc) {
  const Pd0Config& cfg = f.config;
  nc.putAtt("inst_make", "TRDI");
  nc.putAtt("inst_type", "ADCP");
  nc.putAtt("source_file", f.source);
  nc.putAtt("firmware_ver", netCDF::ncDouble,
            cfg.firmware_version + cfg.firmware_revision / 100.0);
  nc.putAtt("beam_angle", netCDF::ncDouble, cfg.beam_angle_deg);
  nc.putAtt("carrier_freq", netCDF::ncDouble, cfg.frequency_khz);
  nc.putAtt("beam_pattern", cfg.convex ? "convex" : "concave");
  nc.putAtt("orientation", cfg.looks_up ? "up" : "down");
  nc.putAtt("n_beams", netCDF::ncInt, cfg.beams);
  nc.putAtt("n_cells", netCDF::ncInt, cfg.cells);
  nc.putAtt("pings_per_ensemble", netCDF::ncInt, cfg.pings_per_ensemble);
  nc.putAtt("cell_size", netCDF::ncDouble, cfg.cell_size_m);
  nc.putAtt("blank_dist", netCDF::ncDouble, cfg.blank_m);
  nc.putAtt("bin1_dist_m", netCDF::ncDouble, cfg.bin1_distance_m);
  nc.putAtt("coord_sys", coordinatesName(cfg.coordinates));
  nc.putAtt("use_pitchroll", cfg.tilts_used ? "yes" : "no");
  nc.putAtt("use_3beam", cfg.three_beam_used ? "yes" : "no");
  nc.putAtt("bin_mapping", cfg.bin_mapping ? "yes" : "no");
  nc.putAtt("heading_misalign_deg", netCDF::ncDouble, cfg.heading_alignment_deg);
  nc.putAtt("magnetic_var_deg", netCDF::ncDouble, cfg.heading_bias_deg);
  nc.putAtt("sensors_src", bits8(cfg.sensor_source));
  nc.putAtt("sensors_avail", bits8(cfg.sensors_available));
  nc.putAtt("serialnum", netCDF::ncUint, cfg.serial_number);
  const auto count = [](std::size_t n) { return static_cast<unsigned long long>(n); };
  nc.putAtt("decode_checksum_failures", netCDF::ncUint64, count(f.report.checksum_failures));
  nc.putAtt("decode_resyncs", netCDF::ncUint64, count(f.report.resyncs));
  nc.putAtt("decode_truncated_trailing_bytes", netCDF::ncUint64,
            count(f.report.truncated_trailing_bytes));
  nc.putAtt("decode_impossible_attitude", netCDF::ncUint64, count(f.report.impossible_attitude));
  nc.putAtt("decode_malformed_ensembles", netCDF::ncUint64, count(f.report.malformed_ensembles));
}

void writeContents(const Pd0File& f, NcGroup& nc) {
  Pd0Dims d;
  d.time = nc.addDim("time", f.ensembles.size());
  d.range = nc.addDim("range", static_cast<std::size_t>(f.config.cells));
  d.beam = nc.addDim("beam", static_cast<std::size_t>(f.config.beams));
  d.dir = nc.addDim("dir", 4);
  writeAxes(f, nc, d);
  writeEnsembleScalars(f, nc, d.time);
  writeProfiles(f, nc, d);
  writeGlobalAttributes(f, nc);
}

}  // namespace

void writePd0Netcdf(const Pd0File& file, const std::string& path) {
  const NetcdfLock netcdf_lock;
  NetcdfOutput out(path, NetcdfFormat::kNetcdf4);
  try {
    writeContents(file, out.root());
  } catch (const std::exception& e) {
    throw std::runtime_error("writePd0Netcdf: " + path + ": " + e.what());
  }
  out.commit();
}

}  // namespace compasscal
