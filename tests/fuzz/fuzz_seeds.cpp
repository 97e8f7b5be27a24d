// Writes the fuzz targets' seed corpora, derived at run time from the
// project's shared instrument files (never copied into the repository):
//   fuzz_seeds DATA_DIR SOURCE_DIR OUT_DIR
// OUT_DIR/cnv:    each shared .cnv cut to its header and first 300 scans
//                 ("# nvalues" rewritten to match);
// OUT_DIR/ladcp:  the first 150 ensembles of each shared down-looking PD0
//                 file as our LADCP netCDF layout, classic format;
// OUT_DIR/codas:  the first 40 profiles of the shared CODAS file, classic;
// OUT_DIR/config: the repository's configs/*.yaml.
// Missing inputs are skipped (the fuzzers then start from fewer seeds).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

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

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: fuzz_seeds DATA_DIR SOURCE_DIR OUT_DIR\n";
    return 2;
  }
  const fs::path data = argv[1], source = argv[2], out = argv[3];
  for (const char* d : {"cnv", "ladcp", "codas", "config"}) fs::create_directories(out / d);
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
  for (const auto& e : fs::directory_iterator(source / "configs", ec))
    if (e.path().extension() == ".yaml")
      attempt("config", e.path(), [&] { fs::copy_file(e.path(), out / "config" / e.path().filename(),
                                                      fs::copy_options::overwrite_existing); });
  std::cout << "fuzz_seeds: " << n << " seed files in " << out << "\n";
  return 0;
}
