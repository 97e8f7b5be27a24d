// Writes the fuzz targets' seed corpora, derived at run time from the
// project's shared instrument files (never copied into the repository):
//   fuzz_seeds DATA_DIR SOURCE_DIR OUT_DIR
// OUT_DIR/cnv:    each shared .cnv cut to its header and first 300 scans
//                 ("# nvalues" rewritten to match);
// OUT_DIR/ladcp:  the first 150 ensembles of each shared down-looking PD0
//                 file as our LADCP netCDF layout, classic format;
// OUT_DIR/codas:  the first 40 profiles of the shared CODAS file, classic;
// OUT_DIR/config: the repository's configs/*.yaml;
// OUT_DIR/mat:    the shared CODAS MATLAB file's adp struct, each numeric
//                 field cut to its first 30 profiles (columns), written as
//                 an uncompressed MAT v5 file (so that mutations reach the
//                 array elements, not a zlib checksum);
// OUT_DIR/gps:    a small GPS CSV in each of the reader's time forms.
// OUT_DIR/summary: a small summary.json of a run's shape.
// Missing inputs are skipped (the fuzzers then start from fewer seeds).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <matio.h>

#include "compasscal/io/codas_netcdf.h"
#include "compasscal/io/ladcp_netcdf.h"
#include "compasscal/io/pd0_cast.h"
#include "compasscal/io/pd0_reader.h"

namespace fs = std::filesystem;
using namespace compasscal;

namespace {

void cnvSeed(const fs::path& in, const fs::path& out) {
  std::ifstream f(in, std::ios::binary);
  std::ofstream o(out, std::ios::binary);
  std::string line;
  bool data = false;
  int scans = 0;
  std::ostringstream header, body;
  while (std::getline(f, line)) {
    if (!data) {
      if (line.rfind("# nvalues", 0) == 0) continue;  // rewritten below
      header << line << "\n";
      if (line.rfind("*END*", 0) == 0) data = true;
    } else if (scans++ < 300) {
      body << line << "\n";
    }
  }
  o << "# nvalues = " << std::min(scans, 300) << "\n" << header.str() << body.str();
}

template <class T>
void keepFirst(std::vector<T>* v, std::size_t n) {
  if (v->size() > n) v->resize(n);
}

void ladcpSeed(const fs::path& in, const fs::path& out) {
  const Pd0File f = readPd0File(in.string());
  LadcpStationFile s{4, pd0ToLadcpCast(f)};
  LadcpCast& c = s.cast;
  const std::size_t J = std::min<std::size_t>(150, c.ensembles()), B = c.bins();
  for (auto* v : {&c.time, &c.depth, &c.heading, &c.pitch, &c.roll}) keepFirst(v, J);
  for (auto* v : {&c.u, &c.v, &c.w}) keepFirst(v, J * B);
  for (double& z : c.depth)
    if (!std::isfinite(z)) z = 100;  // the seed's depths (the CTD's role)
  writeLadcpNetcdf(s, out.string(), NetcdfFormat::kClassic);
}

void codasSeed(const fs::path& in, const fs::path& out) {
  SadcpProfiles s = readCodasNetcdf(in.string());
  const std::size_t T = std::min<std::size_t>(40, s.profiles()), C = s.cells;
  for (auto* v : {&s.time, &s.lon, &s.lat}) keepFirst(v, T);
  for (auto* v : {&s.depth, &s.u, &s.v}) keepFirst(v, T * C);
  writeCodasNetcdf(s, "seed", out.string(), NetcdfFormat::kClassic);
}

}  // namespace

/// The field f of a struct read by matio, cut to its first `keep` columns
/// when it has more (numeric 2-D arrays); other fields copied whole.
matvar_t* firstColumns(const matvar_t* f, std::size_t keep) {
  if (f->rank != 2 || f->dims[1] <= keep || f->isComplex || !f->data ||
      (f->class_type != MAT_C_DOUBLE && f->class_type != MAT_C_SINGLE))
    return Mat_VarDuplicate(f, 1);
  // (column-major: the first `keep` columns are the first rows * keep values)
  std::size_t dims[2] = {f->dims[0], keep};
  return Mat_VarCreate(f->name, f->class_type, f->data_type, 2, dims, f->data, 0);
}

void matSeed(const fs::path& in, const fs::path& out) {
  mat_t* m = Mat_Open(in.c_str(), MAT_ACC_RDONLY);
  if (!m) throw std::runtime_error("cannot open");
  matvar_t* adp = Mat_VarRead(m, "adp");
  Mat_Close(m);
  if (!adp || adp->class_type != MAT_C_STRUCT) throw std::runtime_error("no struct adp");
  const unsigned n = Mat_VarGetNumberOfFields(adp);
  char* const* names = Mat_VarGetStructFieldnames(adp);
  std::size_t one[2] = {1, 1};
  std::vector<const char*> nn(names, names + n);
  matvar_t* cut = Mat_VarCreateStruct("adp", 2, one, nn.data(), n);
  for (unsigned i = 0; i < n; ++i) {
    const matvar_t* f = Mat_VarGetStructFieldByIndex(adp, i, 0);
    if (f) Mat_VarSetStructFieldByIndex(cut, i, 0, firstColumns(f, 30));
  }
  mat_t* w = Mat_CreateVer(out.c_str(), nullptr, MAT_FT_MAT5);
  if (!w) throw std::runtime_error("cannot write");
  Mat_VarWrite(w, cut, MAT_COMPRESSION_NONE);
  Mat_Close(w);
  Mat_VarFree(cut);
  Mat_VarFree(adp);
}

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: fuzz_seeds DATA_DIR SOURCE_DIR OUT_DIR\n";
    return 2;
  }
  const fs::path data = argv[1], source = argv[2], out = argv[3];
  for (const char* d : {"cnv", "ladcp", "codas", "config", "mat", "gps", "summary"})
    fs::create_directories(out / d);
  int n = 0;
  auto attempt = [&](const char* what, const fs::path& in, auto&& make) {
    try {
      make();
      ++n;
    } catch (const std::exception& e) {
      std::cerr << "fuzz_seeds: " << what << " " << in << ": " << e.what() << "\n";
    }
  };
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(data / "ladcp", ec)) {
    const fs::path p = e.path();
    if (p.extension() == ".cnv")
      attempt("cnv", p, [&] { cnvSeed(p, out / "cnv" / p.filename()); });
    if (p.extension() == ".000" && p.stem().string().find("01m") != std::string::npos)
      attempt("ladcp", p, [&] { ladcpSeed(p, out / "ladcp" / (p.stem().string() + ".nc")); });
  }
  const fs::path codas = data / "sadcp" / "os150bb.nc";
  if (fs::exists(codas)) attempt("codas", codas, [&] { codasSeed(codas, out / "codas" / "os150bb_40.nc"); });
  const fs::path mat = data / "ladcp" / "WS1501_codas3_sadcp.mat";
  if (fs::exists(mat)) attempt("mat", mat, [&] { matSeed(mat, out / "mat" / "WS1501_adp_30.mat"); });
  attempt("gps", out / "gps", [&] {
    std::ofstream(out / "gps" / "fixes.csv")
        << "time,lat,lon,speed\n# a comment\n2015-01-13T06:07:54Z,26.9945,-79.6160,1\n"
           "2015-01-13 06:08:54.5Z,26.9946,-79.6161,2\n1421129395.0,26.9947,280.3838,3\n";
  });
  attempt("summary", out / "summary", [&] {
    // the shape of a run's summary.json (app/run_outputs.cpp), cut short
    std::ofstream(out / "summary" / "summary.json")
        << R"j({"software": "compasscal", "cruise": "demo", "config": "configs/demo.yaml",)j"
           R"j( "declination": "igrf13", "counts": {"stations": 3, "used": 2, "skipped": 1},)j"
           R"j( "skipped": [{"station": 3, "source": "raw/STA_003.000", "reason": "no SADCP"}],)j"
           R"j( "warnings": ["1 pair(s) of stations"], "station_warnings": [{"station": 1,)j"
           R"j( "warning": "outside_ctd_record"}], "inputs": {"simulate": "demo", "seed": 1},)j"
           R"j( "settings": {"down_minutes": 20.0, "up_minutes": 20.0, "sadcp_layer_m": [20, 300]},)j"
           R"j( "joint": {"step": "per sqrt(day)", "q_by_segment": [{"segment": "A", "stations": 2,)j"
           R"j( "q_deg": 2.0, "candidates": [{"q_deg": 0.5, "m2_log_evidence": 3.5, "weight": 0.2},)j"
           R"j( {"q_deg": 2.0, "m2_log_evidence": 1.0, "weight": 0.8}]}]}, "joint_constant": {},)j"
           R"j( "model_choice": {"done": true, "note": "", "folds": 5, "segments": [{"segment": "A",)j"
           R"j( "recommended": "hard_iron", "set_aside": "", "scores": [{"model": "sinusoid",)j"
           R"j( "note": "", "cv": 12.5, "delta": 1.5, "delta_se": 0.5, "stations": 2}]}]},)j"
           R"j( "hard_iron": {"done": true, "walk_time_step": "day", "walk_by_segment": [],)j"
           R"j( "segments": [{"segment": "A", "bf_nT": 1000.5, "br_nT": null}]}})j";
  });
  for (const auto& e : fs::directory_iterator(source / "configs", ec))
    if (e.path().extension() == ".yaml")
      attempt("config", e.path(), [&] { fs::copy_file(e.path(), out / "config" / e.path().filename(),
                                                      fs::copy_options::overwrite_existing); });
  std::cout << "fuzz_seeds: " << n << " seed files in " << out << "\n";
  return 0;
}
