// compasscal: PD0 -> netCDF-4 (see pd0_netcdf.h).
#include "compasscal/io/pd0_netcdf.h"
#include "compasscal/io/netcdf_lock.h"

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
using netCDF::NcFile;
using netCDF::NcVar;

std::string bits8(unsigned v) {
  std::string s(8, '0');
  for (int i = 0; i < 8; ++i) {
    if (v & (1u << (7 - i))) s[static_cast<std::size_t>(i)] = '1';
  }
  return s;
}

NcVar addFloat(NcFile& nc, const std::string& name, const std::vector<NcDim>& dims,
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

void writeContents(const Pd0File& f, NcFile& nc) {
  const Pd0Config& cfg = f.config;
  const std::size_t nj = f.ensembles.size();
  const std::size_t nc_cells = static_cast<std::size_t>(cfg.cells);
  const std::size_t nb = static_cast<std::size_t>(cfg.beams);
  NcDim dt = nc.addDim("time", nj);
  NcDim dr = nc.addDim("range", nc_cells);
  NcDim db = nc.addDim("beam", nb);
  NcDim dd = nc.addDim("dir", 4);

  {
    std::vector<double> t;
    for (const Pd0Ensemble& e : f.ensembles) t.push_back(e.time);
    NcVar v = nc.addVar("time", netCDF::ncDouble, dt);
    v.setFill(true, std::numeric_limits<double>::quiet_NaN());
    v.putAtt("units", "seconds since 1970-01-01");
    v.putAtt("calendar", "proleptic_gregorian");
    v.putAtt("standard_name", "time");
    v.putVar(t.data());
  }
  {
    std::vector<float> r;
    for (std::size_t c = 0; c < nc_cells; ++c) r.push_back(static_cast<float>(cfg.cellDistance(static_cast<int>(c))));
    NcVar v = addFloat(nc, "range", {dr}, r, "m", "Profile Range");
    v.putAtt("description", "Distance to the center of each depth bin");
  }
  {
    std::vector<int> b;
    for (std::size_t k = 0; k < nb; ++k) b.push_back(static_cast<int>(k + 1));
    NcVar v = nc.addVar("beam", netCDF::ncInt, db);
    v.putVar(b.data());
  }
  {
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
  }
  addFloat(nc, "heading", {dt}, perEnsemble(f, [](const Pd0Ensemble& e) { return e.heading_deg; }),
           "degree", "Heading");
  addFloat(nc, "pitch", {dt}, perEnsemble(f, [](const Pd0Ensemble& e) { return e.pitch_deg; }),
           "degree", "Pitch");
  addFloat(nc, "roll", {dt}, perEnsemble(f, [](const Pd0Ensemble& e) { return e.roll_deg; }),
           "degree", "Roll");
  addFloat(nc, "temp", {dt}, perEnsemble(f, [](const Pd0Ensemble& e) { return e.temperature_c; }),
           "degree_C", "Temperature");
  addFloat(nc, "salinity", {dt},
           perEnsemble(f, [](const Pd0Ensemble& e) { return e.salinity_ppt; }), "psu", "Salinity");
  addFloat(nc, "c_sound", {dt},
           perEnsemble(f, [](const Pd0Ensemble& e) { return e.sound_speed_m_s; }), "m s-1",
           "Speed of Sound");
  addFloat(nc, "depth", {dt}, perEnsemble(f, [](const Pd0Ensemble& e) { return e.depth_m; }), "m",
           "Depth");
  addFloat(nc, "pressure", {dt},
           perEnsemble(f, [](const Pd0Ensemble& e) { return e.pressure_dbar; }), "dbar",
           "Pressure");

  const Pd0Velocities rec = recordedVelocities(f);
  {
    NcVar v = addFloat(nc, "vel", {dd, dr, dt}, dirRangeTime(rec), "m s-1", "Water Velocity");
    v.putAtt("ref_frame", coordinatesName(cfg.coordinates));
  }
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
    NcVar v = addFloat(nc, "vel_earth", {dd, dr, dt}, dirRangeTime(earth), "m s-1",
                       "Water Velocity, earth frame (east, north, up, error)");
    v.putAtt("ref_frame", "earth");
  }
  for (int which = 0; which < 3; ++which) {
    const char* name = which == 0 ? "amp" : which == 1 ? "corr" : "prcnt_gd";
    std::vector<std::uint8_t> out(nb * nc_cells * nj);
    for (std::size_t j = 0; j < nj; ++j) {
      const Pd0Ensemble& e = f.ensembles[j];
      const std::vector<std::uint8_t>& src =
          which == 0 ? e.echo_intensity : which == 1 ? e.correlation : e.percent_good;
      for (std::size_t c = 0; c < nc_cells; ++c)
        for (std::size_t k = 0; k < nb; ++k) out[(k * nc_cells + c) * nj + j] = src[c * nb + k];
    }
    NcVar v = nc.addVar(name, netCDF::ncUbyte, {db, dr, dt});
    v.putAtt("units", which == 2 ? "%" : "1");
    v.putVar(out.data());
  }
  if (any_bt) {
    std::vector<float> dist(4 * nj);
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t j = 0; j < nj; ++j)
        dist[k * nj + j] = f.ensembles[j].has_bottom_track
                               ? static_cast<float>(f.ensembles[j].bt_range_m[k])
                               : std::numeric_limits<float>::quiet_NaN();
    NcDim d4 = nb == 4 ? db : nc.addDim("bt_beam", 4);
    addFloat(nc, "dist_bt", {d4, dt}, dist, "m", "Bottom Track Measured Depth");
    NcVar v = addFloat(nc, "vel_bt", {dd, dt}, dirTime(rec), "m s-1", "Platform Velocity from Bottom Track");
    v.putAtt("ref_frame", coordinatesName(cfg.coordinates));
    if (have_earth) {
      addFloat(nc, "vel_bt_earth", {dd, dt}, dirTime(earth), "m s-1",
               "Bottom Track Velocity, earth frame (east, north, up, error)");
    }
  }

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
  nc.putAtt("decode_checksum_failures", netCDF::ncUint64,
            static_cast<unsigned long long>(f.report.checksum_failures));
  nc.putAtt("decode_resyncs", netCDF::ncUint64, static_cast<unsigned long long>(f.report.resyncs));
  nc.putAtt("decode_truncated_trailing_bytes", netCDF::ncUint64,
            static_cast<unsigned long long>(f.report.truncated_trailing_bytes));
  nc.putAtt("decode_impossible_attitude", netCDF::ncUint64,
            static_cast<unsigned long long>(f.report.impossible_attitude));
  nc.putAtt("decode_malformed_ensembles", netCDF::ncUint64,
            static_cast<unsigned long long>(f.report.malformed_ensembles));
}

}  // namespace

void writePd0Netcdf(const Pd0File& file, const std::string& path) {
  const std::string tmp = path + ".partial";
  const NetcdfLock netcdf_lock;
  try {
    {
      NcFile nc(tmp, NcFile::replace, NcFile::nc4);
      writeContents(file, nc);
      nc.close();
    }
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error("writePd0Netcdf: " + path + ": " + e.what());
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("writePd0Netcdf: " + path + ": cannot rename " + tmp + " into place");
  }
}

}  // namespace compasscal
