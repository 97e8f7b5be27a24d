// compasscal: the command-line program, a thin shell over the library.
//
//   compasscal run CRUISE.yaml [--out DIR] [--truth truth.csv] [--quiet] [--jobs N]
//   compasscal run A.yaml B.yaml ... --out DIR [--jobs N]   (a batch: DIR/<cruise>/, DIR/index.csv)
//   compasscal simulate SCENARIO.yaml --out DIR [--seed N] [--format netcdf|pd0]
//   compasscal pd0 FILE.000 --out FILE.nc
//   compasscal report OUT
//   compasscal apply CRUISE.yaml --from OUT --out DIR [--model NAME]
//
//   compasscal --version
//
// Exit codes (README "Exit codes"): 0 success, 1 a data file is unreadable
// or wrong (a batch: some cruise failed), 2 bad config or arguments, 3
// outputs written but the joint fit did not converge (a batch: for some
// cruise), 4 outputs written but no station was usable.
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <set>

#include "compasscal/io/folder_lock.h"
#include "compasscal/app/apply_correction.h"
#include "compasscal/app/cruise_batch.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/io/pd0_netcdf.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/app/station_warnings.h"
#include "compasscal/simulate/simulator.h"
#include "compasscal/io/yaml_fields.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/core/parallel_for.h"
#include "compasscal/report/cruise_report.h"
#include "compasscal_git_commit.h"  // COMPASSCAL_GIT_COMMIT (generated at build time)

using namespace compasscal;

#ifndef COMPASSCAL_GIT_COMMIT
#define COMPASSCAL_GIT_COMMIT "unknown"
#endif

namespace {

constexpr int kExitDataError = 1;
constexpr int kExitUsage = 2;
constexpr int kExitNotConverged = 3;
constexpr int kExitNothingUsable = 4;
/// --jobs above this is no machine's core count (a typo, a negative number
/// read as unsigned): refused with the range.
constexpr int kMaxJobs = 1024;

/// A problem with the command's arguments (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

bool isFolder(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

/// The folder an output file goes into must exist, and the file must not be
/// the input (pd0 X --out X would overwrite the raw data).
void checkOutputFile(const std::string& out, const std::string& input) {
  const auto slash = out.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : out.substr(0, slash);
  if (!isFolder(folder))
    throw UsageError("--out " + out + ": the folder " + folder + " does not exist");
  if (isFolder(out)) throw UsageError("--out " + out + ": is a folder; give the netCDF file to write");
  struct stat a, b;
  if (out == input || (::stat(out.c_str(), &a) == 0 && ::stat(input.c_str(), &b) == 0 &&
                       a.st_dev == b.st_dev && a.st_ino == b.st_ino))
    throw UsageError("--out " + out + " is the input file: it would be overwritten");
}

/// figures/, stations.nc and report.html of an output folder.
/// Draw a folder's report; the line that says what was written.
std::string reportLine(const std::string& folder, const FigureOptions& figures = {}) {
  const CruiseReportFiles files = writeCruiseReport(folder, stationColumnAttributes(), figures);
  return "report: " + folder + "/" + files.html + ", " + folder + "/" + files.stations_netcdf +
         ", " + std::to_string(files.figures.size()) + " figures in " + folder +
         "/figures/ (PNG + SVG)";
}

void printReport(const std::string& folder) { std::cout << reportLine(folder) << "\n"; }

/// The run's progress on stderr: rewritten in place on a terminal, every 25%
/// of a stage as separate lines otherwise.
class ProgressPrinter {
 public:
  void operator()(const RunProgress& p) {
    if (p.total <= 0) return;
    const int pct = 100 * p.done / p.total;
    if (p.stage != stage_) {
      stage_ = p.stage;
      last_ = -1;
    }
    if (tty_) {
      std::fprintf(stderr, "\r%s: %d/%d %s (%d%%)", p.stage.c_str(), p.done, p.total,
                   p.unit.c_str(), pct);
      if (p.done == p.total) std::fprintf(stderr, "\n");
    } else if (pct / 25 != last_ / 25 || p.done == p.total) {
      std::fprintf(stderr, "%s: %d/%d %s (%d%%)\n", p.stage.c_str(), p.done, p.total,
                   p.unit.c_str(), pct);
    }
    last_ = pct;
  }

 private:
  std::string stage_;
  int last_ = -1;
  bool tty_ = ::isatty(2);
};

/// The first kMaxListedLines of `lines`, indented, then how many more there
/// are and where they all are: a pattern over a range with gaps can skip
/// tens of thousands of stations, each said in the outputs.
void printFirstLines(const std::vector<std::string>& lines, const char* what,
                     const char* where) {
  constexpr std::size_t kMaxListedLines = 20;
  for (std::size_t i = 0; i < lines.size() && i < kMaxListedLines; ++i)
    std::cout << "  " << lines[i] << "\n";
  if (lines.size() > kMaxListedLines)
    std::cout << "  ... and " << lines.size() - kMaxListedLines << " more " << what << " ("
              << lines.size() << " in all, " << where << ")\n";
}

/// The run's exit code and, when it is not 0, what stderr says of it.
struct RunVerdict {
  int code = 0;
  std::string message;
};

RunVerdict verdictOf(const CruiseConfig& config, const CruiseResult& R) {
  if (!R.stations.empty() && R.skipped() == static_cast<int>(R.stations.size()))
    return {kExitNothingUsable, "compasscal: no usable station: all " +
                                    std::to_string(R.stations.size()) +
                                    " were skipped (reasons above and in stations.csv); outputs "
                                    "written, exit code " + std::to_string(kExitNothingUsable)};
  // exit code 3 only when a recommended model did not converge (the others
  // are warnings in the outputs)
  if (R.choice.done && !R.choice.recommended_converged)
    return {3, "compasscal: the recommended model of some segment did not converge (see "
               "summary.json model_choice); outputs written, exit code 3"};
  if (!R.choice.done && config.joint_enabled && !R.joint.converged)
    return {kExitNotConverged, "compasscal: the joint fit did not converge (" +
                                   R.joint.termination + "); outputs written, exit code " +
                                   std::to_string(kExitNotConverged)};
  return {};
}

/// Run one cruise, write and print its outputs; the verdict.  (The result
/// is released before the report is drawn: the drawing processes are
/// forked from a smaller process.)
RunVerdict runAndPrint(const CruiseConfig& config, const RunOptions& opt) {
  const CruiseResult R = runCruise(config, opt);
  writeRunOutputs(R, config.output_folder);
  std::cout << "cruise " << config.cruise << ": " << R.stations.size() << " stations, "
            << R.skipped() << " skipped\n";
  std::vector<std::string> skipped;
  for (const auto& st : R.stations) {
    if (!st.skipped) continue;
    // (a reason that begins with the station, as the raw loader's do, says it once)
    const std::string own = "station " + std::to_string(st.number) + ": ";
    const std::string reason =
        st.skip_reason.rfind(own, 0) == 0 ? st.skip_reason.substr(own.size()) : st.skip_reason;
    // (-1: a file unread, so its station number unknown; stations.csv says -1)
    const std::string which = st.number >= 0 ? "station " + std::to_string(st.number)
                                             : "a station of unknown number";
    skipped.push_back("skipped " + which + " (" + st.source + "): " + reason);
  }
  printFirstLines(skipped, "skipped stations",
                  "each in stations.csv (column skipped) and summary.json (skipped)");
  std::vector<std::string> warnings;
  for (const auto& w : R.warnings) warnings.push_back("warning: " + w);
  printFirstLines(warnings, "warnings", "each in summary.json (warnings)");
  std::cout << formatWarningCounts(R) << "\n";
  if (R.stations.size() <= 10) std::cout << "\n" << formatStationReport(R);
  if (config.joint_enabled) std::cout << "\n" << formatEvidence(R);
  std::cout << "\n" << formatTable1(R) << "\n";
  std::cout << "outputs: " << config.output_folder
            << "/{stations.csv,table1.csv,summary.json,corrected.nc}\n"
            << formatExportsNote(R);
  return verdictOf(config, R);
}

int cmdRun(const std::string& config_path, const std::string& out, const std::string& truth,
           bool quiet, int jobs) {
  CruiseConfig config = readCruiseConfig(config_path);
  if (!out.empty()) config.output_folder = out;
  checkOutputFolder(config, config.output_folder);
  const FolderLock lock(config.output_folder);  // held through the report: no second run mixes in
  RunOptions opt;
  opt.truth_file = truth;
  opt.threads = jobs;
  config.compare.threads = jobs;  // the model choice's fold refits too
  if (!quiet) opt.progress = ProgressPrinter();
  if (!config.use_sadcp)
    std::cout << "no shipboard ADCP (inputs.sadcp absent): the calibration rests on the "
                 "LADCP-only evidence (heading oscillation of spinning casts"
              << (fitsHeadsSeparately(config) ? ", the compass comparison of the two heads" : "")
              << ") and the random-walk prior\n";
  const RunVerdict verdict = runAndPrint(config, opt);
  FigureOptions figures;  // the figures on as many processes as the run's threads, up to 2
  figures.processes = std::clamp(resolveThreads(jobs), 1, 2);
  std::cout << reportLine(config.output_folder, figures) << "\n";
  if (verdict.code != 0) std::cerr << verdict.message << "\n";
  return verdict.code;
}

/// "hard_iron 6 files, heading_dependent_joint 4, constant 2": the models
/// applied, in the order they first appear.
std::string filesByModel(const ApplyReport& r) {
  std::vector<std::pair<std::string, int>> n;
  for (const AppliedFile& f : r.files) {
    auto it = std::find_if(n.begin(), n.end(), [&](const auto& m) { return m.first == f.model; });
    if (it == n.end()) n.emplace_back(f.model, 1);
    else ++it->second;
  }
  std::string out;
  for (std::size_t i = 0; i < n.size(); ++i)
    out += (i ? ", " : "") + n[i].first + " " + std::to_string(n[i].second) +
           (i == 0 ? (n[i].second == 1 ? " file" : " files") : "");
  return out;
}

int cmdApply(const std::string& config_path, const std::string& from, const std::string& out,
             const std::string& model) {
  ApplyOptions opt;
  opt.from_folder = from;
  opt.out_folder = out;
  if (!model.empty()) opt.setModel(model);  // before the config: a wrong name is said first
  const CruiseConfig config = readCruiseConfig(config_path);
  const ApplyReport r = applyCorrection(config, opt);
  if (opt.model_given)
    std::cout << "applied " << r.model << " to " << r.files.size() << " PD0 files:\n";
  else
    std::cout << "applied the run's recommended model per segment (" << filesByModel(r)
              << ") to " << r.files.size() << " PD0 files:\n";
  for (const AppliedFile& f : r.files) {
    std::printf("  station %3d %-4s %s -> %s (%s): %zu of %zu ensembles, mean |C| %.2f deg",
                f.station, f.head.c_str(), f.input.c_str(), f.output.c_str(), f.model.c_str(),
                f.patched, f.ensembles, f.mean_abs_correction_deg);
    if (f.velocity_pairs_turned) std::printf(", %zu earth velocities turned", f.velocity_pairs_turned);
    if (f.bottom_track_turned) std::printf(", %zu bottom-track turned", f.bottom_track_turned);
    if (!f.mounting.empty()) std::printf(", %s", f.mounting.c_str());
    std::printf("\n");
  }
  for (const auto& w : r.warnings) std::cout << "  warning: " << w << "\n";
  std::cout << "run them: compasscal run " << r.cruise_yaml << "\n"
            << "LDEO_IX / LADCPproc terms: " << r.corrections_csv << "\n";
  return 0;
}

int cmdBatch(const std::vector<std::string>& configs, const std::string& out, bool quiet,
             int jobs) {
  const FolderLock lock(out);  // the batch's index and cruise folders: one batch at a time
  BatchOptions opt;
  opt.output_root = out;
  opt.jobs = jobs;
  opt.on_done = [quiet](const BatchCruise& b, int done, int total) {
    if (quiet && b.ok) return;
    std::fprintf(stderr, "[%d/%d] %s: %s", done, total, b.config.c_str(),
                 b.ok ? (b.joint_converged ? "ok" : "ok, joint fit not converged") : "FAILED");
    if (b.ok)
      std::fprintf(stderr, " (%d stations, %d skipped, %.1f s)\n", b.stations, b.skipped, b.seconds);
    else
      std::fprintf(stderr, ": %s\n", b.error.c_str());
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<BatchCruise> cruises = runBatch(configs, opt);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writeBatchIndex(cruises, out);
  // the reports split over the jobs' processes (PLplot keeps global state,
  // so processes, each drawing its figures alone); a failed one is said and
  // the others still drawn
  const int processes = std::clamp(resolveThreads(jobs), 1, 16);
  FigureOptions figures;
  figures.processes = 1;  // (the cruises are what is split, as their runs were)
  std::cout.flush();  // (the children must not inherit unwritten output)
  const int reports_failed = drawReports(&cruises, processes, [&](const std::string& folder) {
    return reportLine(folder, figures);
  });
  for (const BatchCruise& b : cruises) {
    if (!b.report_summary.empty()) std::cout << b.report_summary << "\n";
    if (!b.report_error.empty())
      std::fprintf(stderr, "%s: the report failed (its tables are written): %s\n",
                   b.config.c_str(), b.report_error.c_str());
  }
  int failed = 0, unconverged = 0;
  for (const BatchCruise& b : cruises) {
    failed += !b.ok;
    unconverged += b.ok && !b.joint_converged;
  }
  char took[32];
  std::snprintf(took, sizeof took, "%.1f", seconds);
  std::cout << "batch: " << cruises.size() << " cruises in " << took << " s (the reports after), "
            << cruises.size() - failed << " written (" << unconverged
            << " with a joint fit that did not converge), " << failed
            << " failed" << (reports_failed ? ", " + std::to_string(reports_failed) + " reports failed" : "")
            << "; index: " << out << "/index.csv, " << out << "/index.json\n";
  return failed || reports_failed ? kExitDataError : unconverged ? kExitNotConverged : 0;
}

int cmdSimulate(const std::string& scenario_path, const std::string& out, long seed,
                const SimulationOutput& output) {
  Scenario s = readScenario(scenario_path);
  if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
  const int N = s.totalStations();
  SimulatedCruise sim = simulateCruise(s, [&](int d, int n) {
    if (d == n || d % 10 == 0) std::fprintf(stderr, "simulate: %d/%d stations\n", d, n);
  });
  writeSimulation(sim, s, out, output);
  std::cout << "simulated " << N << " stations of '" << s.name << "' (seed " << s.seed
            << ") into " << out << "/ ("
            << (output.format == SimulationFormat::kPd0
                    ? "cruise.yaml, raw/*.000, raw/*.cnv, raw/README.txt, sadcp.nc, truth.csv"
                    : "cruise.yaml, sadcp.nc, ladcp/, truth.csv")
            << ")\n";
  return 0;
}

/// A CLI11 check that the text names a value of E ("" if so), else the
/// message naming the valid ones.
template <class E>
std::function<std::string(const std::string&)> enumCheck() {
  return [](const std::string& text) {
    E v{};
    return parseEnum(text, &v) ? std::string()
                               : "unknown value '" + text + "' (valid: " + enumChoices<E>() + ")";
  };
}

int cmdPd0(const std::string& file, const std::string& out) {
  checkOutputFile(out, file);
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

/// The station threads allocate and free buffers of 0.1-10 MB each (a
/// file's bytes, a cast's bins, the reduction's operators).  glibc hands
/// such blocks out as fresh mmap pages and returns them at free, so every
/// station pays the kernel's page faults and zeroing again; keeping them in
/// the heap reuses the pages (a raw 160-station run: system time 0.42-0.47
/// -> 0.40-0.43 s, wall 1-3% less, the same peak memory;
/// benchmarks/RESULTS.md, "Freed memory kept for reuse").
static void keepFreedMemoryForReuse() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

int main(int argc, char** argv) {
  keepFreedMemoryForReuse();
  CLI::App app{"compasscal: post-cruise LADCP compass calibration against shipboard ADCP"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("compasscal ") + COMPASSCAL_VERSION + " (git " +
                                        COMPASSCAL_GIT_COMMIT + ")");
  std::string out, truth, scenario, format = "netcdf";
  std::vector<std::string> configs;
  bool quiet = false;
  long seed = -1;
  int jobs = 0;
  auto* run = app.add_subcommand("run", "reduce, fit and report a cruise (or several: a batch)");
  run->add_option("config", configs, "cruise YAML config(s)")->required();
  run->add_option("--out", out,
                  "output folder (overrides output.folder); with several configs the batch "
                  "folder: one subfolder per cruise, index.csv and index.json");
  run->add_option("--truth", truth, "truth.csv of a simulated cruise (one config only)");
  run->add_option("--jobs", jobs,
                  "threads over stations (one config) or cruises at once (several), and "
                  "processes drawing the figures (up to 2) or the cruises' reports; "
                  "0 = the machine's cores")
      ->check(CLI::Range(0, kMaxJobs));
  run->add_flag("--quiet", quiet, "no progress line");
  auto* sim = app.add_subcommand("simulate", "simulate a cruise into files");
  sim->add_option("scenario", scenario, "scenario YAML")->required();
  sim->add_option("--out", out, "output folder")->required();
  sim->add_option("--seed", seed, "random seed (overrides the scenario's)");
  sim->add_option("--format", format, "netcdf (our layout + cruise.yaml) or pd0 (raw PD0 + CNV files)")
      ->check(enumCheck<SimulationFormat>());
  std::string coordinates = "beam";
  sim->add_option("--coordinates", coordinates, "pd0: beam (default) or earth coordinates")
      ->check(enumCheck<SimulatedPd0Frame>());
  std::string pd0_file;
  auto* pd0 = app.add_subcommand("pd0", "decode an RDI PD0 file into netCDF (dolfyn names)");
  pd0->add_option("file", pd0_file, "PD0 file")->required();
  pd0->add_option("--out", out, "netCDF file to write")->required();
  std::string report_folder;
  auto* report = app.add_subcommand("report", "figures, stations.nc and report.html of an output folder");
  report->add_option("folder", report_folder, "output folder of a run")->required();
  std::string from, model;
  auto* apply = app.add_subcommand("apply", "write PD0 copies with the fitted correction applied");
  std::string apply_config;
  apply->add_option("config", apply_config, "cruise YAML config (raw PD0 inputs)")->required();
  apply->add_option("--from", from, "output folder of the run whose correction is applied")->required();
  apply->add_option("--out", out, "folder for the corrected files (not an input folder)")->required();
  apply->add_option("--model", model,
                    "recommended (default) | heading_independent | heading_dependent_grid | "
                    "heading_dependent_joint | hard_iron | constant | deviation_card | five_term");
  // CLI11 reports an unknown subcommand as "A subcommand is required" or as
  // an unexpected argument: name it
  if (argc > 1 && argv[1][0] != '-') {
    std::set<std::string> known;
    for (const CLI::App* sub : app.get_subcommands({})) known.insert(sub->get_name());
    if (!known.count(argv[1])) {
      std::string names;
      for (const std::string& k : known) names += (names.empty() ? "" : ", ") + k;
      std::cerr << "compasscal: unknown subcommand '" << argv[1] << "' (subcommands: " << names
                << "; see compasscal --help)\n";
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  try {
    if (*run && configs.size() > 1) {
      if (out.empty() || !truth.empty()) {
        std::cerr << "compasscal: several configs (a batch) need --out DIR and take no --truth\n";
        return kExitUsage;
      }
      return cmdBatch(configs, out, quiet, jobs);
    }
    if (*run) return cmdRun(configs.front(), out, truth, quiet, jobs);
    if (*sim) {
      SimulationOutput output;  // the names were checked above
      parseEnum(format, &output.format);
      parseEnum(coordinates, &output.frame);
      return cmdSimulate(scenario, out, seed, output);
    }
    if (*pd0) return cmdPd0(pd0_file, out);
    if (*apply) return cmdApply(apply_config, from, out, model);
    if (*report) {
      const FolderLock lock(report_folder);  // not while a run writes or swaps that folder
      printReport(report_folder);
      return 0;
    }
  } catch (const ConfigError& e) {
    std::cerr << "compasscal: config error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const FolderBusyError& e) {
    std::cerr << "compasscal: " << e.what() << "\n";
    return kExitUsage;
  } catch (const UsageError& e) {
    std::cerr << "compasscal: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "compasscal: error: " << e.what() << "\n";
    return kExitDataError;
  }
  return kExitUsage;
}
