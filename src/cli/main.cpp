// compasscal: the command-line program, a thin shell over the library.
//
//   compasscal run CRUISE.yaml [--out DIR] [--truth truth.csv] [--quiet]
//   compasscal simulate SCENARIO.yaml --out DIR [--seed N] [--format netcdf|pd0]
//   compasscal pd0 FILE.000 --out FILE.nc
//
// Exit codes: 0 success, 1 failure while working, 2 bad config or arguments,
// 3 outputs written but the joint fit did not converge.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/io/pd0_netcdf.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/yaml_fields.h"

using namespace compasscal;

namespace {

int cmdRun(const std::string& config_path, const std::string& out, const std::string& truth,
           bool quiet) {
  CruiseConfig config = readCruiseConfig(config_path);
  if (!out.empty()) config.output_folder = out;
  RunOptions opt;
  opt.truth_file = truth;
  opt.progress = !quiet;
  CruiseResult R = runCruise(config, opt);
  writeRunOutputs(R, config.output_folder);
  std::cout << "cruise " << config.cruise << ": " << R.stations.size() << " stations, "
            << R.skipped() << " skipped\n";
  for (const auto& st : R.stations)
    if (st.skipped)
      std::cout << "  skipped station " << st.number << " (" << st.source << "): "
                << st.skip_reason << "\n";
  if (R.stations.size() <= 10) std::cout << "\n" << formatStationReport(R);
  std::cout << "\n" << formatTable1(R) << "\n";
  std::cout << "outputs: " << config.output_folder
            << "/{stations.csv,table1.csv,summary.json,corrected.nc}\n";
  if (config.joint_enabled && !R.joint.converged) {
    std::cerr << "compasscal: the joint fit did not converge (" << R.joint.termination
              << "); outputs written, exit code 3\n";
    return 3;
  }
  return 0;
}

int cmdSimulate(const std::string& scenario_path, const std::string& out, long seed,
                const std::string& format) {
  Scenario s = readScenario(scenario_path);
  if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
  const int N = s.totalStations();
  SimulatedCruise sim = simulateCruise(s, [&](int d, int n) {
    if (d == n || d % 10 == 0) std::fprintf(stderr, "simulate: %d/%d stations\n", d, n);
  });
  if (format == "pd0") {
    writeSimulatedCruiseRaw(sim, s, out);
    std::cout << "simulated " << N << " stations of '" << s.name << "' (seed " << s.seed
              << ") into " << out << "/ (cruise.yaml, raw/*.000, raw/*.cnv, raw/README.txt, sadcp.nc, truth.csv)\n";
    return 0;
  }
  writeSimulatedCruise(sim, s, out);
  std::cout << "simulated " << N << " stations of '" << s.name << "' (seed " << s.seed
            << ") into " << out << "/ (cruise.yaml, sadcp.nc, ladcp/, truth.csv)\n";
  return 0;
}

int cmdPd0(const std::string& file, const std::string& out) {
  const Pd0File f = readPd0File(file);
  writePd0Netcdf(f, out);
  const Pd0DecodeReport& r = f.report;
  const Pd0Config& c = f.config;
  std::printf("%s: %.0f kHz, %d beams, %.0f deg %s, %s-looking, firmware %d.%d, serial %u\n",
              file.c_str(), c.frequency_khz, c.beams, c.beam_angle_deg,
              c.convex ? "convex" : "concave", c.looks_up ? "up" : "down", c.firmware_version,
              c.firmware_revision, static_cast<unsigned>(c.serial_number));
  std::printf("  %d cells of %.2f m, first at %.2f m; EX = 0x%02x; heading alignment EA %.2f deg, "
              "heading bias EB %.2f deg; heading %s\n",
              c.cells, c.cell_size_m, c.bin1_distance_m, c.coord_transform,
              c.heading_alignment_deg, c.heading_bias_deg,
              c.headingFromSensor() ? "from the internal compass" : "not from a sensor");
  std::cout << file << ": " << r.ensembles_decoded << " ensembles decoded ("
            << coordinatesName(f.config.coordinates) << " coordinates), "
            << r.checksum_failures << " checksum failures, " << r.resyncs << " resyncs, "
            << r.truncated_trailing_bytes << " truncated trailing bytes, "
            << r.malformed_ensembles << " malformed, " << r.impossible_attitude
            << " with impossible attitude\n";
  for (const auto& w : r.warnings) std::cout << "  warning: " << w << "\n";
  std::cout << "written: " << out << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"compasscal: post-cruise LADCP compass calibration against shipboard ADCP"};
  app.require_subcommand(1);
  std::string config, out, truth, scenario, format = "netcdf";
  bool quiet = false;
  long seed = -1;
  auto* run = app.add_subcommand("run", "reduce, fit and report a cruise");
  run->add_option("config", config, "cruise YAML config")->required();
  run->add_option("--out", out, "output folder (overrides output.folder)");
  run->add_option("--truth", truth, "truth.csv of a simulated cruise");
  run->add_flag("--quiet", quiet, "no progress line");
  auto* sim = app.add_subcommand("simulate", "simulate a cruise into files");
  sim->add_option("scenario", scenario, "scenario YAML")->required();
  sim->add_option("--out", out, "output folder")->required();
  sim->add_option("--seed", seed, "random seed (overrides the scenario's)");
  sim->add_option("--format", format, "netcdf (our layout + cruise.yaml) or pd0 (raw PD0 + CNV files)")
      ->check(CLI::IsMember({"netcdf", "pd0"}));
  std::string pd0_file;
  auto* pd0 = app.add_subcommand("pd0", "decode an RDI PD0 file into netCDF (dolfyn names)");
  pd0->add_option("file", pd0_file, "PD0 file")->required();
  pd0->add_option("--out", out, "netCDF file to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*run) return cmdRun(config, out, truth, quiet);
    if (*sim) return cmdSimulate(scenario, out, seed, format);
    if (*pd0) return cmdPd0(pd0_file, out);
  } catch (const ConfigError& e) {
    std::cerr << "compasscal: config error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "compasscal: error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
