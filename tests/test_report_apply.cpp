// Figures, report.html, stations.nc and `compasscal apply` on small simulated
// raw cruises: the report shows data and refers only to files that exist;
// the correction applied to the PD0 files removes what the run found
// (round trip), and the corrected files differ from the originals only in
// the bytes the correction must change.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <sys/resource.h>
#include <filesystem>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <fstream>
#include <map>
#include <netcdf>
#include <regex>
#include <set>
#include <sys/stat.h>

#include "compasscal/app/apply_correction.h"
#include "compasscal/app/station_columns.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/csv_text.h"
#include "compasscal/app/cruise_config.h"
#include "compasscal/app/cruise_run.h"
#include "compasscal/io/pd0_heading_patch.h"
#include "compasscal/io/pd0_reader.h"
#include "compasscal/io/pd0_writer.h"
#include "compasscal/report/compass_comparison_curve.h"
#include "compasscal/report/cruise_report.h"
#include "compasscal/report/output_tables.h"
#include "compasscal/report/process_split.h"
#include "compasscal/report/stations_netcdf.h"
#include "compasscal/app/simulation_files.h"
#include "compasscal/simulate/simulator.h"
#include "fixtures.h"

using namespace compasscal;

namespace {

std::vector<std::uint8_t> fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

/// A decoded PNG (8-bit RGB or RGBA, non-interlaced: what cairo writes).
struct Image {
  int w = 0, h = 0, channels = 0;
  std::vector<std::uint8_t> px;  // h rows of w * channels
  bool ok = false;
};

unsigned be32(const std::uint8_t* p) {
  return (unsigned(p[0]) << 24) | (unsigned(p[1]) << 16) | (unsigned(p[2]) << 8) | p[3];
}

Image decodePng(const std::vector<std::uint8_t>& b) {
  Image im;
  static const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() < 33 || !std::equal(sig, sig + 8, b.begin())) return im;
  std::vector<std::uint8_t> idat;
  int depth = 0, type = 0, interlace = 0;
  for (std::size_t p = 8; p + 12 <= b.size();) {
    const unsigned len = be32(&b[p]);
    const std::string kind(b.begin() + p + 4, b.begin() + p + 8);
    if (p + 12 + len > b.size()) return im;
    const std::uint8_t* d = &b[p + 8];
    // every chunk's CRC must hold
    if (crc32(crc32(0, &b[p + 4], 4), d, len) != be32(d + len)) return im;
    if (kind == "IHDR") {
      im.w = static_cast<int>(be32(d));
      im.h = static_cast<int>(be32(d + 4));
      depth = d[8];
      type = d[9];
      interlace = d[12];
    } else if (kind == "IDAT") {
      idat.insert(idat.end(), d, d + len);
    }
    p += 12 + len;
  }
  if (depth != 8 || (type != 2 && type != 6) || interlace != 0) return im;
  im.channels = type == 2 ? 3 : 4;
  const std::size_t stride = static_cast<std::size_t>(im.w) * im.channels;
  std::vector<std::uint8_t> raw((stride + 1) * im.h);
  uLongf n = raw.size();
  if (uncompress(raw.data(), &n, idat.data(), idat.size()) != Z_OK || n != raw.size()) return im;
  im.px.assign(stride * im.h, 0);
  const int bpp = im.channels;
  for (int y = 0; y < im.h; ++y) {
    const std::uint8_t f = raw[y * (stride + 1)];
    const std::uint8_t* src = &raw[y * (stride + 1) + 1];
    std::uint8_t* row = &im.px[y * stride];
    const std::uint8_t* up = y ? &im.px[(y - 1) * stride] : nullptr;
    for (std::size_t x = 0; x < stride; ++x) {
      const int a = x >= std::size_t(bpp) ? row[x - bpp] : 0;
      const int bb = up ? up[x] : 0;
      const int c = up && x >= std::size_t(bpp) ? up[x - bpp] : 0;
      int v = src[x];
      switch (f) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += bb; break;
        case 3: v += (a + bb) / 2; break;
        case 4: {
          const int p = a + bb - c, pa = std::abs(p - a), pb = std::abs(p - bb), pc = std::abs(p - c);
          v += pa <= pb && pa <= pc ? a : (pb <= pc ? bb : c);
          break;
        }
        default: return im;
      }
      row[x] = static_cast<std::uint8_t>(v);
    }
  }
  im.ok = true;
  return im;
}

/// Pixels of a clearly coloured (not grey, not white) hue inside the plot
/// area: the data, since axes, text and segment shading are black or grey.
int colouredPixels(const Image& im) {
  int n = 0;
  for (int y = im.h / 10; y < im.h * 9 / 10; ++y)
    for (int x = im.w * 8 / 100; x < im.w * 75 / 100; ++x) {
      const std::uint8_t* p = &im.px[(static_cast<std::size_t>(y) * im.w + x) * im.channels];
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (hi - lo > 60) ++n;
    }
  return n;
}

/// A small dual-head (or single-head) raw cruise: sim_dualhead_raw with
/// 6 + 4 stations, without the scenario's 4 fresh-wire (spinning) stations
/// (6 stations of which 5 spin leave a and b to the prior: a round trip
/// then measures the estimator's noise, not the correction).
std::string simulateRaw(const std::string& tag, Pd0Coordinates coords, bool up_head) {
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.compasses[0].stations = 6;
  s.compasses[1].stations = 4;
  s.up_looker = up_head;
  s.fresh_wire_stations = 0;
  const SimulatedCruise sim = simulateCruise(s);
  const std::string dir = compasscal_test::tempFolder(tag);
  writeSimulatedCruiseRaw(sim, s, dir, coords);
  if (up_head) {
    // apply corrects the other head through the down compass (the referral,
    // up_compass: down); the per-head fit does not run the hard-iron model
    std::ifstream in(dir + "/cruise.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string key = "head: both\n";
    const auto at = yaml.find(key);
    if (at != std::string::npos) yaml.insert(at + key.size(), "    up_compass: down\n");
    std::ofstream(dir + "/cruise.yaml") << yaml;
  }
  return dir;
}

/// run as the CLI does: fit, write the outputs, then the report.
CruiseReportFiles runInto(const std::string& config, const std::string& out) {
  CruiseConfig c = readCruiseConfig(config);
  RunOptions o;
  const CruiseResult R = runCruise(c, o);
  writeRunOutputs(R, out);
  return writeCruiseReport(out, stationColumnAttributes());
}

/// RMS over stations of the first-harmonic amplitude (deg) of model m.
double rmsAmplitude(const RunOutputFolder& run, CorrectionModel m) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
    HeadingModel h;
    if (!stationCorrection(run.stations, i, m, &h)) continue;
    double a = 0, b = 0, amp = 0, ph = 0;
    firstHarmonic(h, &a, &b);
    amplitudePhase(a, b, &amp, &ph);
    s += amp * amp;
    ++n;
  }
  return n ? std::sqrt(s / n) : NAN;
}

/// RMS over used stations of |LADCP - SADCP| of the mean cast (cm/s).
double rmsMisfit(const RunOutputFolder& run, const std::string& key) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
    const double du = run.stations.number(i, "mean_" + key + "_du_cm_s");
    const double dv = run.stations.number(i, "mean_" + key + "_dv_cm_s");
    if (!std::isfinite(du) || !std::isfinite(dv)) continue;
    s += du * du + dv * dv;
    ++n;
  }
  return n ? std::sqrt(s / n) : NAN;
}

const std::vector<std::string> kSimulatedFigures = {
    "misfit_orig",     "misfit_joint",   "misfit_hard_iron", "heading_dependent_ab",
    "constant_offset", "amplitude_vs_H", "headings_and_flow"};

void expectReportShowsData(const std::string& out, const CruiseReportFiles& files,
                           bool dual_head,
                           const std::vector<std::string>& required = kSimulatedFigures) {
  ASSERT_GE(files.figures.size(), 6u);
  std::set<std::string> names;
  for (const FigureFile& f : files.figures) {
    names.insert(f.name);
    const Image im = decodePng(fileBytes(out + "/" + f.png));
    ASSERT_TRUE(im.ok) << f.png << " is not a valid PNG";
    EXPECT_EQ(im.w, f.width_px) << f.png;
    EXPECT_EQ(im.h, f.height_px) << f.png;
    // (an empty plot area has none; WS1501's a, b figure, whose recommended
    // constant has no a, b since 2026-12-25, shows two lone grid points,
    // about 290)
    EXPECT_GT(colouredPixels(im), 200) << f.png << ": no data drawn in the plot area";
    EXPECT_TRUE(exists(out + "/" + f.svg)) << f.svg;
  }
  for (const std::string& n : required) EXPECT_TRUE(names.count(n)) << n;
  EXPECT_EQ(names.count("compass_comparison"), dual_head ? 1u : 0u);
  // report.html: every local reference exists, nothing from the network, no script
  std::ifstream in(out + "/report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  const std::regex ref("(src|href)=\"([^\"#][^\"]*)\"");
  int refs = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), ref); it != std::sregex_iterator();
       ++it) {
    ++refs;
    EXPECT_TRUE(exists(out + "/" + (*it)[2].str())) << "report.html refers to " << (*it)[2];
  }
  EXPECT_GE(refs, static_cast<int>(2 * files.figures.size()));
  // stations.nc: every column of stations.csv, values and the column table's units
  {
    const CsvTable csv = readCsvTable(out + "/stations.csv");
    netCDF::NcFile nc(out + "/stations.nc", netCDF::NcFile::read);
    std::map<std::string, ColumnAttributes> attr;
    for (const ColumnAttributes& a : stationColumnAttributes()) attr[a.name] = a;
    for (const std::string& c : csv.columns) {
      const netCDF::NcVar v = nc.getVar(c);
      ASSERT_FALSE(v.isNull()) << "stations.nc lacks " << c;
      ASSERT_TRUE(attr.count(c)) << c << " is not in the column table";
      if (attr[c].kind != ColumnKind::kReal) continue;
      std::string units;
      v.getAtt("units").getValues(units);
      EXPECT_EQ(units, attr[c].units) << c;
      std::vector<double> x(csv.rows.size());
      v.getVar(x.data());
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double want = csv.number(i, c);
        if (std::isnan(want)) EXPECT_TRUE(std::isnan(x[i])) << c << " row " << i;
        else EXPECT_DOUBLE_EQ(x[i], want) << c << " row " << i;
      }
    }
  }
  // every skipped station and every warning of summary.json is in the page
  const RunSummary sum = readRunSummary(out + "/summary.json");
  auto escaped = [](std::string t) {
    std::string o;
    for (char c : t) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : c == '"' ? "&quot;" : std::string(1, c);
    return o;
  };
  for (const auto& k : sum.skipped_stations)
    EXPECT_NE(html.find(escaped(k.reason)), std::string::npos) << k.reason;
  for (const auto& w : sum.warnings) EXPECT_NE(html.find(escaped(w)), std::string::npos) << w;
  for (const auto& w : sum.station_warnings)
    EXPECT_NE(html.find(escaped(w.text)), std::string::npos) << w.text;
}

/// Which bytes of each ensemble the correction may change: the heading (2
/// bytes), the checksum (2), and in earth coordinates E and N of every cell
/// and of the bottom track.
std::set<std::size_t> allowedBytes(const Pd0File& f, const std::vector<std::uint8_t>& b) {
  std::set<std::size_t> ok;
  auto u16 = [&](std::size_t p) { return unsigned(b[p]) | (unsigned(b[p + 1]) << 8); };
  const bool earth = f.config.coordinates == Pd0Coordinates::Earth;
  for (const Pd0Ensemble& e : f.ensembles) {
    const std::size_t p = e.byte_offset, nbytes = u16(p + 2), nt = b[p + 5];
    ok.insert({p + nbytes, p + nbytes + 1});
    for (std::size_t t = 0; t < nt; ++t) {
      const std::size_t off = p + u16(p + 6 + 2 * t);
      const unsigned id = u16(off);
      if (id == 0x0080) ok.insert({off + 18, off + 19});
      if (earth && id == 0x0100)
        for (int c = 0; c < f.config.cells; ++c)
          for (int k = 0; k < 4; ++k) ok.insert(off + 2 + 8 * c + k);
      if (earth && id == 0x0600)
        for (int k = 0; k < 4; ++k) ok.insert(off + 24 + k);
    }
  }
  return ok;
}

void expectOnlyAllowedBytesDiffer(const std::string& original, const std::string& corrected) {
  const auto a = fileBytes(original), b = fileBytes(corrected);
  ASSERT_EQ(a.size(), b.size()) << corrected;
  const Pd0File f = decodePd0(a.data(), a.size(), original);
  const std::set<std::size_t> ok = allowedBytes(f, a);
  std::size_t diff = 0, heading_changed = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) {
      ++diff;
      ASSERT_TRUE(ok.count(i)) << corrected << ": byte " << i << " changed";
    }
  const Pd0File g = decodePd0(b.data(), b.size(), corrected);
  ASSERT_EQ(g.ensembles.size(), f.ensembles.size());
  EXPECT_EQ(g.report.checksum_failures, 0u);
  for (std::size_t k = 0; k < f.ensembles.size(); ++k)
    heading_changed += f.ensembles[k].heading_deg != g.ensembles[k].heading_deg;
  EXPECT_GT(heading_changed, f.ensembles.size() / 2) << corrected;
  EXPECT_GT(diff, 0u);
}

/// The whole round trip on one raw cruise.
void roundTrip(const std::string& dir, bool dual_head) {
  const std::string out1 = dir + "/out1";
  const CruiseReportFiles rep1 = runInto(dir + "/cruise.yaml", out1);
  expectReportShowsData(out1, rep1, dual_head);

  const CruiseConfig config = readCruiseConfig(dir + "/cruise.yaml");
  ApplyOptions opt;
  opt.from_folder = out1;
  opt.out_folder = dir + "/applied";
  const ApplyReport ap = applyCorrection(config, opt);
  // the run's recommended model (its best_model column)
  EXPECT_EQ(ap.model, correctionModelName(recommendedModel(readRunOutputFolder(out1))));
  ASSERT_EQ(ap.files.size(), config.raw_stations.size() * (dual_head ? 2 : 1));
  for (const AppliedFile& f : ap.files) expectOnlyAllowedBytesDiffer(f.input, f.output);
  EXPECT_TRUE(exists(ap.corrections_csv));

  const std::string out2 = dir + "/out2";
  runInto(ap.cruise_yaml, out2);
  const RunOutputFolder r1 = readRunOutputFolder(out1), r2 = readRunOutputFolder(out2);
  const CorrectionModel m = recommendedModel(r1);
  const double amp1 = rmsAmplitude(r1, m), amp2 = rmsAmplitude(r2, m);
  EXPECT_GT(amp1, 2.0) << "the simulated compass error should be visible";
  EXPECT_LE(amp2, 0.3 * amp1) << "heading-dependent amplitude left after apply";
  double best = INFINITY;
  for (const char* key : {"grid", "joint", "hard_iron"}) best = std::min(best, rmsMisfit(r1, key));
  EXPECT_LE(rmsMisfit(r2, "orig"), 1.25 * best)
      << "uncorrected misfit of the applied files against the first run's best heading-dependent";
}

}  // namespace

TEST(ApplyCorrection, RoundTripBeamCoordinatesDualHead) {
  REQUIRE_SHARED();
  roundTrip(simulateRaw("apply_beam", Pd0Coordinates::Beam, true), true);
}

namespace {

/// RMS over stations of a fit's first-harmonic amplitude (deg), from
/// stations.csv's PREFIX_a_deg and PREFIX_b_deg (e.g. "joint", "up_joint").
double jointAmplitude(const RunOutputFolder& run, const std::string& prefix) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i) {
    const double a = run.stations.number(i, prefix + "_a_deg");
    const double b = run.stations.number(i, prefix + "_b_deg");
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    sum += a * a + b * b;
    ++n;
  }
  return n ? std::sqrt(sum / n) : NAN;
}

/// Each head with its own compass (up_compass: own, the default): applying
/// `model` ("" for the recommended one) gives every up file `up_model`; a
/// second run on the applied files finds the up head's error gone.
void ownCompassRoundTrip(const std::string& folder, const std::string& model,
                         const std::string& up_model) {
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.compasses[0].stations = 8;
  s.compasses[1].stations = 6;
  s.seed = 4711;
  const std::string dir = compasscal_test::tempFolder(folder);
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir, Pd0Coordinates::Beam);
  const CruiseConfig config = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_EQ(config.raw.up_compass, UpCompass::kOwn);
  runInto(dir + "/cruise.yaml", dir + "/out1");
  ApplyOptions opt;
  opt.from_folder = dir + "/out1";
  opt.out_folder = dir + "/applied";
  if (!model.empty()) opt.setModel(model);
  const ApplyReport ap = applyCorrection(config, opt);
  int up_files = 0;
  for (const AppliedFile& f : ap.files)
    if (f.head == "up") {
      ++up_files;
      EXPECT_EQ(f.model, up_model) << f.input;
    }
  EXPECT_EQ(up_files, static_cast<int>(config.raw_stations.size()));
  runInto(ap.cruise_yaml, dir + "/out2");
  const double before = jointAmplitude(readRunOutputFolder(dir + "/out1"), "up_joint");
  const double after = jointAmplitude(readRunOutputFolder(dir + "/out2"), "up_joint");
  std::printf("[apply own compass, %s] up head amplitude %.2f deg before, %.2f after\n",
              up_model.c_str(), before, after);
  EXPECT_GT(before, 2.0);
  EXPECT_LE(after, 0.3 * before);
}

}  // namespace

// The recommended model: the up head's files get its own fitted sinusoid.
TEST(ApplyCorrection, RoundTripDualHeadEachHeadItsOwnCompass) {
  REQUIRE_SHARED();
  ownCompassRoundTrip("apply_own", "", "up_joint");
}

// --model hard_iron: the up head's files get its own hard-iron field
// (docs/design.md §14), the down head's the down head's.
TEST(ApplyCorrection, RoundTripDualHeadEachHeadItsOwnField) {
  REQUIRE_SHARED();
  ownCompassRoundTrip("apply_own_field", "hard_iron", "up_hard_iron");
}

TEST(ApplyCorrection, RoundTripEarthCoordinates) {
  REQUIRE_SHARED();
  roundTrip(simulateRaw("apply_earth", Pd0Coordinates::Earth, false), false);
}

// A cruise without SADCP (its config says `sadcp: none`): apply writes the
// corrected cruise's config keeping it (it failed with yaml-cpp's
// "operator[] call on a scalar" until 2026-12-24, after writing the PD0
// files), and a second run on the corrected files finds the error gone.
TEST(ApplyCorrection, RoundTripWithoutSadcp) {
  REQUIRE_SHARED();
  Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
  s.seed = 4713;
  const std::string dir = compasscal_test::tempFolder("apply_no_sadcp");
  writeSimulatedCruiseRaw(simulateCruise(s), s, dir, Pd0Coordinates::Beam);
  std::ifstream in(dir + "/cruise.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"sadcp: {format: codas_netcdf, file: sadcp.nc}",
                                            "sadcp: none"},
        {"navigation: sadcp", "navigation: ctd_header"}}) {
    const auto at = yaml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    yaml.replace(at, from.size(), to);
  }
  std::ofstream(dir + "/no_sadcp.yaml") << yaml;
  runInto(dir + "/no_sadcp.yaml", dir + "/out1");
  ApplyOptions opt;
  opt.from_folder = dir + "/out1";
  opt.out_folder = dir + "/applied";
  const ApplyReport ap = applyCorrection(readCruiseConfig(dir + "/no_sadcp.yaml"), opt);
  const CruiseConfig corrected = readCruiseConfig(ap.cruise_yaml);
  EXPECT_FALSE(corrected.use_sadcp);
  runInto(ap.cruise_yaml, dir + "/out2");
  const double before = jointAmplitude(readRunOutputFolder(dir + "/out1"), "joint");
  const double after = jointAmplitude(readRunOutputFolder(dir + "/out2"), "joint");
  std::printf("[apply without SADCP] down head amplitude %.2f deg before, %.2f after\n", before,
              after);
  EXPECT_GT(before, 2.0);
  EXPECT_LE(after, 0.3 * before);
}

// corrections.csv is one CSV table (report/column_table.h) whatever the
// segment is called: a name with a comma and a quote is one quoted field
// (before, the row split into 11 cells under a 10-column header), and its
// terms are the run's recommended first harmonic (stations.csv best_a/b).
TEST(ApplyCorrection, CorrectionsCsvQuotesTheSegmentName) {
  REQUIRE_SHARED();
  const std::string dir = simulateRaw("apply_quoted", Pd0Coordinates::Earth, false);
  std::ifstream in(dir + "/cruise.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const CruiseConfig plain = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_EQ(plain.segments.size(), 2u);
  const std::string old_name = "\"" + plain.segments[1].name + "\"";
  const auto at = yaml.find(old_name);
  ASSERT_NE(at, std::string::npos) << yaml;
  const std::string name = "KVH, \"second\"";
  yaml.replace(at, old_name.size(), "'KVH, \"second\"'");
  std::ofstream(dir + "/cruise.yaml") << yaml;
  const std::string out = dir + "/out";
  runInto(dir + "/cruise.yaml", out);
  const CruiseConfig config = readCruiseConfig(dir + "/cruise.yaml");
  ASSERT_EQ(config.segments[1].name, name);
  ApplyOptions opt;
  opt.from_folder = out;
  opt.out_folder = dir + "/applied";
  const ApplyReport ap = applyCorrection(config, opt);
  // the table without its comment lines
  std::ifstream csv(ap.corrections_csv);
  std::ofstream table(dir + "/corrections_table.csv");
  for (std::string line; std::getline(csv, line);)
    if (line.rfind("#", 0) != 0) table << line << "\n";
  table.close();
  const CsvTable t = readCsvTable(dir + "/corrections_table.csv");  // throws on a split row
  const CsvTable st = readCsvTable(out + "/stations.csv");
  ASSERT_EQ(t.rows.size(), st.rows.size());
  int named = 0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_EQ(t.text(i, "station"), st.text(i, "station"));
    EXPECT_EQ(t.text(i, "segment"), st.text(i, "segment"));
    named += t.text(i, "segment") == name;
    EXPECT_NEAR(t.number(i, "a_deg"), st.number(i, "best_a_deg"), 2e-3) << i;
    EXPECT_NEAR(t.number(i, "b_deg"), st.number(i, "best_b_deg"), 2e-3) << i;
  }
  EXPECT_EQ(named, config.segments[1].last_station - config.segments[1].first_station + 1);
}

// The real dual-head cast: report.html and at least six figures with data
// (one station: no joint sinusoid, no hard-iron walk step to choose, no
// model choice; the report says so).
TEST(CruiseReport, Ws1501LeavesTheReportAndSixFiguresWithData) {
  REQUIRE_SHARED();
  const std::string out = compasscal_test::tempFolder("ws1501_report");
  const CruiseReportFiles files =
      runInto(compasscal_test::sourceDir() + "/configs/ws1501.yaml", out);
  expectReportShowsData(out, files, true,
                        {"misfit_orig", "misfit_const", "misfit_grid", "heading_dependent_ab",
                         "constant_offset", "headings_and_flow", "compass_comparison"});
  for (const FigureFile& f : files.figures) EXPECT_NE(f.name, "model_choice") << "nothing to show";
  std::ifstream in(out + "/report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(html.find("No cross-validated model choice in this run: too few stations"),
            std::string::npos);
  EXPECT_NE(html.find("no model-choice figure"), std::string::npos);
  // the three up - down headings of a dual-head run, each named: the fit's
  // mounting azimuth with its sigma (as summary.json has it), the
  // comparison curve's constant, the station's mean (as stations.csv has
  // it); before, the report showed none of the fitted one
  const RunSummary sum = readRunSummary(out + "/summary.json");
  ASSERT_EQ(sum.mounting.size(), 1u);
  ASSERT_TRUE(sum.mounting[0].fitted);
  char fitted[80];
  std::snprintf(fitted, sizeof fitted, "all: %.2f ± %.2f°", sum.mounting[0].deg,
                sum.mounting[0].sd_deg);
  EXPECT_NE(html.find(std::string("mounting azimuth (up − down heading)</th><td class=t>") +
                      fitted),
            std::string::npos)
      << fitted;
  const CsvTable st = readCsvTable(out + "/stations.csv");
  char station[80];
  std::snprintf(station, sizeof station, "(%s: %.2f°) are each station's circular mean",
                st.text(0, "station").c_str(), st.number(0, "up_minus_down_heading_deg"));
  EXPECT_NE(html.find(station), std::string::npos) << station;
  const auto curves = compassComparisonCurves(readCsvTable(out + "/compass_comparison.csv"), st);
  ASSERT_EQ(curves.size(), 1u);
  char curve[80];
  std::snprintf(curve, sizeof curve, "figure's constant (all %.1f°) is the constant term",
                curves[0].constant_deg);
  EXPECT_NE(html.find(curve), std::string::npos) << curve;
  // `compasscal report` again over an older run's figures: ours that the
  // data no longer support are removed, nothing else
  for (const char* f : {"gcv.png", "model_choice.png", "model_choice.svg", "notes.txt"})
    std::ofstream(out + "/figures/" + f) << "old";
  writeCruiseReport(out, stationColumnAttributes());
  for (const char* f : {"gcv.png", "model_choice.png", "model_choice.svg"})
    EXPECT_FALSE(exists(out + "/figures/" + f)) << f;
  EXPECT_TRUE(exists(out + "/figures/notes.txt"));
  EXPECT_TRUE(exists(out + "/figures/misfit_orig.png"));
}

/// Rewrite column `name` of every row of a CSV file by `edit` (a table the
/// user edited or a tool cut).
void editCsvColumn(const std::string& path, const std::string& name,
                   const std::function<std::string(const std::string&)>& edit) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  ASSERT_FALSE(lines.empty());
  const std::vector<std::string> header = splitCsvLine(lines[0]);
  const auto col = std::find(header.begin(), header.end(), name) - header.begin();
  ASSERT_LT(static_cast<std::size_t>(col), header.size()) << name;
  std::ofstream out(path);
  out << lines[0] << "\n";
  for (std::size_t k = 1; k < lines.size(); ++k) {
    std::vector<std::string> cells = splitCsvLine(lines[k]);
    cells[col] = edit(cells[col]);
    for (std::size_t c = 0; c < cells.size(); ++c) out << (c ? "," : "") << csvField(cells[c]);
    out << "\n";
  }
}

// Station numbers spread over the config's whole range (1 to 999999999;
// here station k renumbered 99999999 k) give the report, and so do values
// far beyond any correction's (1e20 deg); a station number that is none
// (1e20, a table edited by hand) is refused naming the file and row.
// Before, PLplot exited the process from inside a figure ("pldtik:
// magnitude of specified tick spacing is much too small"): the headings
// panel ticked its station axis every 90 stations, and the conversion of
// 1e20 to int was undefined.
TEST(CruiseReport, StationNumbersOverTheirRangeGiveTheReportNeverAnExit) {
  REQUIRE_SHARED();
  const std::string dir = simulateRaw("renumbered", Pd0Coordinates::Beam, false);
  const std::string out = dir + "/out";
  runInto(dir + "/cruise.yaml", out);
  auto spread = [](const std::string& v) { return std::to_string(99999999LL * std::stoll(v)); };
  for (const char* table : {"/stations.csv", "/headings.csv"}) editCsvColumn(out + table, "station", spread);
  for (const char* col : {"const_deg", "grid_a_deg", "joint_const_deg", "package_turns"})
    editCsvColumn(out + "/stations.csv", col, [](const std::string&) { return "1e20"; });
  CruiseReportFiles files;
  ASSERT_NO_THROW(files = writeCruiseReport(out, stationColumnAttributes()));
  EXPECT_GE(files.figures.size(), 6u);
  editCsvColumn(out + "/stations.csv", "station", [](const std::string&) { return "1e20"; });
  try {
    writeCruiseReport(out, stationColumnAttributes());
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stations.csv: row 1: station '1e20' is not a station number"),
              std::string::npos)
        << e.what();
  }
}

// Writes that fail half-way (here a file-size limit of 20 kB, as a full
// disk does, RLIMIT_FSIZE with SIGXFSZ ignored) give an error naming the
// file, never a report of empty figures: every figure left is whole.
// Before, PLplot's cairo driver wrote 0-byte PNG and SVG files without a
// word, and the netCDF message ended in "file: ncFile.cpp line:158".
TEST(CruiseReport, FailedWritesAreSaidAndLeaveNoEmptyFigure) {
  REQUIRE_SHARED();
  const std::string out = compasscal_test::tempFolder("fsize_report");
  runInto(compasscal_test::sourceDir() + "/configs/ws1501.yaml", out);
  for (const auto& e : std::filesystem::directory_iterator(out + "/figures"))
    std::filesystem::remove(e.path());
  struct rlimit old;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  struct rlimit small = old;
  small.rlim_cur = 20000;
  void (*handler)(int) = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message = "(no error)";
  try {
    writeCruiseReport(out, stationColumnAttributes());
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, handler);
  EXPECT_EQ(message.rfind(out + "/", 0), 0u) << message;
  EXPECT_EQ(message.find("ncFile.cpp"), std::string::npos) << message;
  for (const auto& e : std::filesystem::directory_iterator(out + "/figures")) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const bool png = e.path().extension() == ".png";
    EXPECT_TRUE(png ? bytes.size() > 12 && bytes.compare(bytes.size() - 8, 4, "IEND") == 0
                    : bytes.find("</svg>") != std::string::npos)
        << e.path() << ": " << bytes.size() << " bytes";
  }
}

// A model that gives a station no correction: the files are copied
// unchanged and the warning says which model and why (the real WS1501
// cast: one station, the joint sinusoid not identifiable there).
TEST(ApplyCorrection, StationWithoutTheModelsCorrectionIsCopiedAndSaysWhy) {
  REQUIRE_SHARED();
  const std::string out = compasscal_test::tempFolder("ws1501_apply_joint");
  runInto(compasscal_test::sourceDir() + "/configs/ws1501.yaml", out + "/run");
  const CruiseConfig config = readCruiseConfig(compasscal_test::sourceDir() + "/configs/ws1501.yaml");
  ApplyOptions opt;
  opt.from_folder = out + "/run";
  opt.out_folder = out + "/applied";
  opt.setModel("heading_dependent_joint");
  const ApplyReport ap = applyCorrection(config, opt);
  ASSERT_EQ(ap.warnings.size(), 1u);
  const std::string& w = ap.warnings[0];
  EXPECT_NE(w.find("no heading_dependent_joint correction there"), std::string::npos) << w;
  EXPECT_NE(w.find("not identifiable: 1 station"), std::string::npos) << w;
  EXPECT_NE(w.find("files copied unchanged"), std::string::npos) << w;
  for (const AppliedFile& f : ap.files) {
    std::ifstream a(f.input, std::ios::binary), b(f.output, std::ios::binary);
    const std::string x((std::istreambuf_iterator<char>(a)), {}), y((std::istreambuf_iterator<char>(b)), {});
    EXPECT_TRUE(!x.empty() && x == y) << f.output;
  }
  // the hard iron likewise, with its field's note (stations.csv hard_iron_note)
  opt.out_folder = out + "/applied_hard_iron";
  opt.setModel("hard_iron");
  const ApplyReport hi = applyCorrection(config, opt);
  ASSERT_EQ(hi.warnings.size(), 1u);
  EXPECT_NE(hi.warnings[0].find("no hard_iron correction there"), std::string::npos) << hi.warnings[0];
  EXPECT_NE(hi.warnings[0].find("not identifiable: 1 station"), std::string::npos) << hi.warnings[0];
  // a field stronger than H (a table edited by hand) is said as outside the
  // model's domain, not as "not fitted"
  editCsvColumn(opt.from_folder + "/stations.csv", "hard_iron_bf_nT", [](const std::string&) { return "1e6"; });
  editCsvColumn(opt.from_folder + "/stations.csv", "hard_iron_br_nT", [](const std::string&) { return "0"; });
  opt.out_folder = out + "/applied_edited";
  const ApplyReport ed = applyCorrection(config, opt);
  ASSERT_EQ(ed.warnings.size(), 1u);
  EXPECT_NE(ed.warnings[0].find("(its values there lie outside the model's domain (a hard-iron "
                                "field at least as strong as H"),
            std::string::npos)
      << ed.warnings[0];
}

TEST(ApplyCorrection, RefusesToWriteIntoAnInputFolder) {
  REQUIRE_SHARED();
  const std::string dir = simulateRaw("apply_refuse", Pd0Coordinates::Beam, false);
  const CruiseConfig config = readCruiseConfig(dir + "/cruise.yaml");
  ApplyOptions opt;
  opt.from_folder = dir + "/out";
  for (const std::string& bad : {dir, dir + "/raw", dir + "/raw/../raw/"}) {
    opt.out_folder = bad;
    EXPECT_THROW(applyCorrection(config, opt), ConfigError) << bad;
  }
}

// The patcher against a closed form: a +30 deg heading change turns earth
// velocities and bottom track clockwise by 30 deg, nothing else moves.
TEST(Pd0HeadingPatch, TurnsEarthVelocitiesAndBottomTrackByTheHeadingChange) {
  LadcpCast c;
  const int J = 5, B = 3;
  c.bin_distance = {4, 8, 12};
  for (int j = 0; j < J; ++j) {
    c.time.push_back(1.6e9 + j);
    c.heading.push_back(40.0 * j);
    c.pitch.push_back(1.5);
    c.roll.push_back(-2);
    c.depth.push_back(100);
    for (int b = 0; b < B; ++b) {
      c.u.push_back(0.3 + 0.1 * b);
      c.v.push_back(-0.2 + 0.05 * j);
      c.w.push_back(-0.8);
    }
  }
  Pd0WriteOptions wo;
  wo.coordinates = Pd0Coordinates::Earth;
  std::vector<std::uint8_t> bytes = encodePd0(c, wo);
  // put a bottom-track velocity (E 250, N -120 mm/s) into every ensemble
  Pd0File f = decodePd0(bytes.data(), bytes.size(), "<patch>");
  ASSERT_EQ(f.config.coordinates, Pd0Coordinates::Earth);
  for (const Pd0Ensemble& e : f.ensembles) {
    const std::size_t p = e.byte_offset;
    const std::size_t nbytes = bytes[p + 2] | (bytes[p + 3] << 8);
    const std::size_t nt = bytes[p + 5];
    const std::size_t bt = bytes[p + 6 + 2 * (nt - 1)] | (bytes[p + 7 + 2 * (nt - 1)] << 8);
    ASSERT_EQ(bytes[p + bt], 0x00);
    ASSERT_EQ(bytes[p + bt + 1], 0x06);
    const std::int16_t vals[2] = {250, -120};
    for (int k = 0; k < 2; ++k) {
      bytes[p + bt + 24 + 2 * k] = static_cast<std::uint8_t>(vals[k] & 0xFF);
      bytes[p + bt + 25 + 2 * k] = static_cast<std::uint8_t>((vals[k] >> 8) & 0xFF);
    }
    unsigned sum = 0;
    for (std::size_t i = 0; i < nbytes; ++i) sum += bytes[p + i];
    bytes[p + nbytes] = sum & 0xFF;
    bytes[p + nbytes + 1] = (sum >> 8) & 0xFF;
  }
  f = decodePd0(bytes.data(), bytes.size(), "<patch>");
  std::vector<double> h;
  for (const auto& e : f.ensembles) h.push_back(e.heading_deg + 30.0);
  h[2] = NAN;  // left as recorded
  std::vector<std::uint8_t> patched = bytes;
  const Pd0HeadingPatchReport r = patchPd0Headings(&patched, f, h);
  EXPECT_EQ(r.ensembles_patched, 4u);
  EXPECT_EQ(r.ensembles_left, 1u);
  EXPECT_EQ(r.velocity_pairs_turned, 4u * B);
  EXPECT_EQ(r.bottom_track_turned, 4u);
  const Pd0File g = decodePd0(patched.data(), patched.size(), "<patched>");
  ASSERT_EQ(g.ensembles.size(), f.ensembles.size());
  EXPECT_EQ(g.report.checksum_failures, 0u);
  const double cc = std::cos(30 * kDegToRad), sc = std::sin(30 * kDegToRad);
  for (std::size_t k = 0; k < f.ensembles.size(); ++k) {
    const Pd0Ensemble &a = f.ensembles[k], &b = g.ensembles[k];
    const bool turned = k != 2;
    EXPECT_NEAR(b.heading_deg, wrap360(a.heading_deg + (turned ? 30 : 0)), 0.006);
    for (int cell = 0; cell < B; ++cell) {
      const double E = a.velocity_mm_s[cell * 4], N = a.velocity_mm_s[cell * 4 + 1];
      const double e2 = turned ? E * cc + N * sc : E, n2 = turned ? -E * sc + N * cc : N;
      EXPECT_NEAR(b.velocity_mm_s[cell * 4], e2, 0.51);
      EXPECT_NEAR(b.velocity_mm_s[cell * 4 + 1], n2, 0.51);
      EXPECT_EQ(b.velocity_mm_s[cell * 4 + 2], a.velocity_mm_s[cell * 4 + 2]);  // vertical
      EXPECT_EQ(b.velocity_mm_s[cell * 4 + 3], a.velocity_mm_s[cell * 4 + 3]);  // error
    }
    EXPECT_NEAR(b.bt_velocity_mm_s[0], turned ? 250 * cc - 120 * sc : 250, 0.51);
    EXPECT_NEAR(b.bt_velocity_mm_s[1], turned ? -250 * sc - 120 * cc : -120, 0.51);
  }
}

TEST(OutputTables, RecommendedModelFollowsBestModelColumnElseTheBestFitThatRan) {
  const std::string dir = compasscal_test::tempFolder("recommended");
  auto write = [&](const std::string& text) {
    std::ofstream(dir + "/stations.csv") << text;
    RunOutputFolder r;
    r.stations = readCsvTable(dir + "/stations.csv");
    return recommendedModel(r);
  };
  EXPECT_EQ(write("station,segment,joint_a_deg,hard_iron_bf_nT,skipped\n1,A,3,,\n2,A,4,,\n"),
            CorrectionModel::kJoint);
  EXPECT_EQ(write("station,segment,joint_a_deg,hard_iron_bf_nT,skipped\n1,A,3,500,\n"),
            CorrectionModel::kHardIron);
  EXPECT_EQ(write("station,segment,joint_a_deg,hard_iron_bf_nT,skipped\n1,A,,,\n"),
            CorrectionModel::kGrid);
  EXPECT_EQ(write("station,segment,joint_a_deg,hard_iron_bf_nT,best_model,skipped\n"
                  "1,A,3,500,heading_dependent_joint,\n2,A,3,500,heading_dependent_joint,\n"
                  "3,A,3,500,hard_iron,\n"),
            CorrectionModel::kJoint);
}

TEST(OutputTables, SummaryJsonReadBackInTheFilesOrderAndHostileFormsRefused) {
  const std::string dir = compasscal_test::tempFolder("summary_json");
  const std::string path = dir + "/summary.json";
  std::ofstream(path)
      << R"({"software": "compasscal x", "cruise": "c\u00b0", "counts": {"stations": 3, "used": 2,)"
      << R"( "skipped": 1}, "skipped": [{"station": 7, "source": "a.000", "reason": "r"}],)"
      << R"( "warnings": ["w1", "w2"], "station_warnings": [{"station": 2, "warning": "sw"}],)"
      << R"( "settings": {"zeta": 1e-05, "alpha": [1, 2.5], "flag": true, "none": null,)"
      << R"( "down_minutes": 20}, "model_choice": {"done": true, "folds": 5, "segments":)"
      << R"( [{"segment": "A", "recommended": "hard_iron", "scores": [{"model": "sinusoid",)"
      << R"( "cv": 12.5, "delta": 1.5, "delta_se": 0.5, "stations": 9}]}]},)"
      << R"( "hard_iron": {"done": true, "segments": [{"segment": "A", "bf_nT": 100, "br_nT": null}]},)"
      << R"( "oscillation_harmonics": {"mode": "auto", "segments": [{"segment": "A", "stations": 9,)"
      << R"( "a2_deg": 1.5, "b2_deg": -0.5, "a2_sd_deg": 0.2, "b2_sd_deg": 0.3, "chi2": 60,)"
      << R"( "regressed": true}]}})";
  const RunSummary s = readRunSummary(path);
  EXPECT_EQ(s.cruise, "c\u00b0");
  EXPECT_EQ(s.stations, 3);
  EXPECT_EQ(s.skipped, 1);
  ASSERT_EQ(s.skipped_stations.size(), 1u);
  EXPECT_EQ(s.skipped_stations[0].station, 7);
  EXPECT_EQ(s.skipped_stations[0].source, "a.000");
  EXPECT_EQ(s.warnings, (std::vector<std::string>{"w1", "w2"}));
  ASSERT_EQ(s.station_warnings.size(), 1u);
  EXPECT_EQ(s.station_warnings[0].text, "sw");
  // the settings in the file's order, scalars as written
  const std::vector<std::pair<std::string, std::string>> want = {
      {"settings.zeta", "1e-05"}, {"settings.alpha", "[1, 2.5]"}, {"settings.flag", "true"},
      {"settings.none", "null"}, {"settings.down_minutes", "20"}};
  std::vector<std::pair<std::string, std::string>> got;
  for (const auto& kv : s.settings)
    if (kv.first.rfind("settings.", 0) == 0) got.push_back(kv);
  EXPECT_EQ(got, want);
  EXPECT_EQ(s.down_minutes, 20);
  EXPECT_TRUE(s.model_choice_done);
  EXPECT_EQ(s.model_choice_folds, 5);
  ASSERT_EQ(s.model_choice.size(), 1u);
  ASSERT_EQ(s.model_choice[0].scores.size(), 1u);
  EXPECT_EQ(s.model_choice[0].scores[0].delta_se, 0.5);
  EXPECT_EQ(s.model_choice[0].scores[0].stations, 9);
  EXPECT_TRUE(s.hard_iron_done);
  ASSERT_EQ(s.hard_iron_segments.size(), 1u);
  EXPECT_TRUE(std::isnan(s.hard_iron_segments[0].br_nT));
  ASSERT_EQ(s.second_harmonic.size(), 1u);
  EXPECT_EQ(s.second_harmonic[0].segment, "A");
  EXPECT_EQ(s.second_harmonic[0].stations, 9);
  EXPECT_EQ(s.second_harmonic[0].b2_deg, -0.5);
  EXPECT_EQ(s.second_harmonic[0].chi2, 60);
  EXPECT_TRUE(s.second_harmonic[0].regressed);

  auto error = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      readRunSummary(path);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // nested without end: refused, not a crash through the stack (it was)
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  const std::string nested = error(R"({"settings": {"deep": )" + deep + "}}");
  EXPECT_NE(nested.find(path), std::string::npos) << nested;
  EXPECT_NE(nested.find("nested deeper than 64 levels"), std::string::npos) << nested;
  EXPECT_NE(error("{\"cruise\": ").find("not readable as JSON"), std::string::npos);
  EXPECT_NE(error("[1, 2]").find("not a JSON object"), std::string::npos);
  // a scalar where a list stands is no list; numbers beyond int are unknown
  std::ofstream(path) << R"({"skipped": 5, "warnings": "w", "station_warnings":)"
                      << R"( [{"station": 1e300, "warning": "x"}], "counts": {"stations": -1e99}})";
  const RunSummary odd = readRunSummary(path);
  EXPECT_TRUE(odd.skipped_stations.empty());
  EXPECT_TRUE(odd.warnings.empty());
  ASSERT_EQ(odd.station_warnings.size(), 1u);
  EXPECT_EQ(odd.station_warnings[0].station, -1);
  EXPECT_EQ(odd.stations, 0);
}

TEST(StationsNetcdf, SameColumnsAsStationsCsvWithUnitsAndTime) {
  const std::string dir = compasscal_test::tempFolder("stationsnc");
  std::ofstream(dir + "/stations.csv")
      << "station,time,lat,lon,segment,H_nT,mean_orig_du_cm_s,joint_a_deg,joint_note,skipped\n"
         "3,2015-01-12T04:00:00Z,27.1,-79.6,A,24000.5,1.25,3.5,,\n"
         "4,,,,A,,,,no data,too few ensembles\n";
  const CsvTable t = readCsvTable(dir + "/stations.csv");
  writeStationsNetcdf(t, stationColumnAttributes(), "c", dir + "/stations.nc");
  netCDF::NcFile f(dir + "/stations.nc", netCDF::NcFile::read);
  std::string conv;
  f.getAtt("Conventions").getValues(conv);
  EXPECT_EQ(conv, "CF-1.8");
  for (const std::string& c : t.columns) EXPECT_FALSE(f.getVar(c).isNull()) << c;
  double time[2];
  f.getVar("time").getVar(time);
  EXPECT_DOUBLE_EQ(time[0], parseIsoTime("2015-01-12T04:00:00Z"));
  EXPECT_TRUE(std::isnan(time[1]));
  std::string units;
  f.getVar("time").getAtt("units").getValues(units);
  EXPECT_EQ(units, "seconds since 1970-01-01 00:00:00 UTC");
  f.getVar("mean_orig_du_cm_s").getAtt("units").getValues(units);
  EXPECT_EQ(units, "cm s-1");
  f.getVar("H_nT").getAtt("units").getValues(units);
  EXPECT_EQ(units, "nT");
  double du[2];
  f.getVar("mean_orig_du_cm_s").getVar(du);
  EXPECT_DOUBLE_EQ(du[0], 1.25);
  int st[2];
  f.getVar("station").getVar(st);
  EXPECT_EQ(st[1], 4);
  char* reason[2];
  f.getVar("skipped").getVar(reason);
  EXPECT_STREQ(reason[1], "too few ensembles");
  EXPECT_STREQ(reason[0], "");
}

// ---- every model the run can recommend, applied (docs/design.md §9, §12) ----
namespace {

/// A raw single-head cruise whose compasses have hard iron, soft iron and a
/// mounting offset (the full deviation card), 9 + 7 stations: enough for
/// the card fits and the cross-validated model choice (>= 10 stations).
struct CardCruise {
  std::string dir, out;  ///< the raw cruise, the first run's output folder
  SimulatedCruise sim;
};

const CardCruise& cardCruise() {
  static const CardCruise c = [] {
    Scenario s = readScenario(compasscal_test::sourceDir() + "/configs/sim_dualhead_raw.yaml");
    s.seed = 2718;
    s.up_looker = false;
    s.fresh_wire_stations = 0;
    s.compasses[0].stations = 12;
    s.compasses[0].bf_start_nT = s.compasses[0].bf_end_nT = 5000;
    s.compasses[0].br_start_nT = s.compasses[0].br_end_nT = -3000;
    s.compasses[0].soft_iron_start = s.compasses[0].soft_iron_end = {{0.05, 0.03, -0.01, -0.04}};
    s.compasses[0].mounting_deg = 3.0;
    s.compasses[1].stations = 10;
    s.compasses[1].bf_start_nT = s.compasses[1].bf_end_nT = -2500;
    s.compasses[1].br_start_nT = s.compasses[1].br_end_nT = 3500;
    s.compasses[1].soft_iron_start = s.compasses[1].soft_iron_end = {{-0.03, 0.04, 0.02, 0.03}};
    s.compasses[1].mounting_deg = -2.0;
    CardCruise c;
    c.sim = simulateCruise(s);
    c.dir = compasscal_test::tempFolder("apply_models");
    writeSimulatedCruiseRaw(c.sim, s, c.dir, Pd0Coordinates::Beam);
    c.out = c.dir + "/out1";
    runInto(c.dir + "/cruise.yaml", c.out);
    return c;
  }();
  return c;
}

/// The true package heading (deg, magnetic) behind a measured one: the
/// simulator's compass physics (cardCompassReading) inverted by fixed-point
/// iteration, independent of HeadingModel.
double trueHeading(const TruthRow& t, double measured_deg) {
  double x = measured_deg;
  for (int it = 0; it < 200; ++it) {
    const double r = cardCompassReading(x, t.soft_iron, t.bf_nT, t.br_nT, t.H_nT, t.mounting_deg);
    const double d = wrap180(r - measured_deg);
    x -= d;
    if (std::fabs(d) < 1e-10) break;
  }
  return wrap360(x);
}

/// Least-squares amplitude (RMS over the samples) of e's part in the span
/// of basis functions of theta.
double representedRms(const std::vector<double>& theta, const std::vector<double>& e,
                      const std::vector<std::function<double(double)>>& basis) {
  const std::size_t p = basis.size();
  std::vector<double> N(p * p, 0), r(p, 0);
  for (std::size_t k = 0; k < e.size(); ++k)
    for (std::size_t i = 0; i < p; ++i) {
      const double fi = basis[i](theta[k]);
      r[i] += fi * e[k];
      for (std::size_t j = 0; j < p; ++j) N[i * p + j] += fi * basis[j](theta[k]);
    }
  // Gauss-Jordan (p <= 5, well conditioned for headings around the circle)
  for (std::size_t c = 0; c < p; ++c) {
    const double piv = N[c * p + c];
    for (std::size_t j = 0; j < p; ++j) N[c * p + j] /= piv;
    r[c] /= piv;
    for (std::size_t i = 0; i < p; ++i) {
      if (i == c) continue;
      const double f = N[i * p + c];
      for (std::size_t j = 0; j < p; ++j) N[i * p + j] -= f * N[c * p + j];
      r[i] -= f * r[c];
    }
  }
  double s = 0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    double fit = 0;
    for (std::size_t i = 0; i < p; ++i) fit += r[i] * basis[i](theta[k]);
    s += fit * fit;
  }
  return std::sqrt(s / e.size());
}

double rmsOf(const std::vector<double>& e) {
  double s = 0;
  for (double x : e) s += x * x;
  return std::sqrt(s / e.size());
}

class ApplyEveryModel : public ::testing::TestWithParam<std::string> {};

}  // namespace

// Each model applied to the raw cruise: the corrected heading of every
// ensemble against the simulator's true heading.  The part of the true error
// that the model can represent (the mean for the constants, the first
// harmonic for the sinusoids and hard iron, mean + two harmonics for the
// cards), fitted over each segment's ensembles, must be mostly gone, and
// the whole error smaller than before.
TEST_P(ApplyEveryModel, CorrectedHeadingAgainstTheSimulatorsTruth) {
  REQUIRE_SHARED();
  const std::string name = GetParam();
  const CardCruise& cc = cardCruise();
  const CruiseConfig config = readCruiseConfig(cc.dir + "/cruise.yaml");
  ApplyOptions opt;
  opt.from_folder = cc.out;
  opt.out_folder = cc.dir + "/applied_" + name;
  opt.setModel(name);
  const ApplyReport ap = applyCorrection(config, opt);
  if (name != "recommended") {
    EXPECT_EQ(ap.model, name);
  }
  std::map<int, const TruthRow*> truth;
  for (const TruthRow& t : cc.sim.truth) truth[t.station] = &t;
  // per segment: measured heading, error before, error after
  std::map<std::string, std::vector<double>> theta, before, after;
  std::map<std::string, std::string> model_of;  // the model applied in each segment
  // the per-station means of the errors, per ensemble (what a constant per
  // station represents)
  std::map<std::string, std::vector<double>> station_mean_before, station_mean_after;
  ASSERT_EQ(ap.files.size(), config.raw_stations.size());
  for (const AppliedFile& f : ap.files) {
    ASSERT_NE(f.model, "none") << "station " << f.station << " has no " << name << " correction";
    if (name != "recommended") {
      EXPECT_EQ(f.model, name);
    }
    const auto a = fileBytes(f.input), b = fileBytes(f.output);
    const Pd0File fa = decodePd0(a.data(), a.size(), f.input), fb = decodePd0(b.data(), b.size(), f.output);
    ASSERT_EQ(fa.ensembles.size(), fb.ensembles.size());
    const TruthRow& t = *truth.at(f.station);
    model_of[t.segment] = f.model;
    std::vector<double> th, eb, ea;
    for (std::size_t k = 0; k < fa.ensembles.size(); ++k) {
      if (!fa.ensembles[k].attitude_ok) continue;
      const double m = fa.ensembles[k].heading_deg, corrected = fb.ensembles[k].heading_deg;
      const double truth_deg = trueHeading(t, m);
      th.push_back(m);
      eb.push_back(wrap180(m - truth_deg));
      ea.push_back(wrap180(corrected - truth_deg));
    }
    ASSERT_FALSE(th.empty());
    double mb = 0, ma = 0;
    for (std::size_t k = 0; k < th.size(); ++k) {
      mb += eb[k] / th.size();
      ma += ea[k] / th.size();
    }
    const std::string& g = t.segment;
    theta[g].insert(theta[g].end(), th.begin(), th.end());
    before[g].insert(before[g].end(), eb.begin(), eb.end());
    after[g].insert(after[g].end(), ea.begin(), ea.end());
    station_mean_before[g].insert(station_mean_before[g].end(), th.size(), mb);
    station_mean_after[g].insert(station_mean_after[g].end(), th.size(), ma);
  }
  using B = std::function<double(double)>;
  const B one = [](double) { return 1.0; };
  const B c1 = [](double x) { return std::cos(x * kDegToRad); };
  const B s1 = [](double x) { return std::sin(x * kDegToRad); };
  const B c2 = [](double x) { return std::cos(2 * x * kDegToRad); };
  const B s2 = [](double x) { return std::sin(2 * x * kDegToRad); };
  for (const auto& kv : theta) {
    const std::string& g = kv.first;
    CorrectionModel m;
    ASSERT_TRUE(parseCorrectionModel(model_of[g], &m)) << model_of[g];
    std::vector<B> basis;
    switch (m) {
      case CorrectionModel::kConstant:
      case CorrectionModel::kJointConstant: basis = {one}; break;  // per station, below
      case CorrectionModel::kGrid:
      case CorrectionModel::kJoint:
      case CorrectionModel::kHardIron: basis = {c1, s1}; break;
      case CorrectionModel::kDeviationCard:
      case CorrectionModel::kFiveTerm: basis = {one, c1, s1, c2, s2}; break;
    }
    // a constant per station represents each station's mean error; the
    // others their harmonics over the segment's ensembles
    const bool constant = basis.size() == 1;
    const double rep_before = constant ? rmsOf(station_mean_before[g])
                                       : representedRms(kv.second, before[g], basis);
    const double rep_after = constant ? rmsOf(station_mean_after[g])
                                      : representedRms(kv.second, after[g], basis);
    std::printf("[ %s ] segment %s (%s): true error RMS %.2f -> %.2f deg; the model's part "
                "%.2f -> %.2f deg\n",
                name.c_str(), g.c_str(), model_of[g].c_str(), rmsOf(before[g]), rmsOf(after[g]), rep_before, rep_after);
    // A constant is what the velocities of the virtual casts see (their
    // windows and reference weights), not the plain mean over the cast's
    // ensembles: on kiting casts that wobble and on spinning casts it leaves
    // about half of the ensemble mean (ratios measured 0.33-0.65 on seeds
    // 2718, 2719 and 2720; the other models' at most 0.23).
    const double allowed = constant ? 0.7 : 0.3;
    EXPECT_GT(rep_before, 2.0) << g << ": the simulated error should have this part";
    EXPECT_LE(rep_after, allowed * rep_before) << g << ": " << name << " left its own part";
    EXPECT_LT(rmsOf(after[g]), rmsOf(before[g])) << g;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ApplyEveryModel,
                         ::testing::Values("recommended", "heading_independent",
                                           "heading_dependent_grid", "heading_dependent_joint",
                                           "hard_iron", "constant", "deviation_card", "five_term"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// deviation_table.csv: C at every 10 deg of measured heading for every
// model with one, the recommended by name; checked against each model
// rebuilt from stations.csv's own columns (report/output_tables.h, the path
// `compasscal apply` takes), on the card cruise where every model is fitted.
TEST(DeviationTable, EveryModelAndTheRecommendedAgreeWithStationsCsv) {
  const CardCruise& c = cardCruise();
  const RunOutputFolder run = readRunOutputFolder(c.out);
  const CsvTable table = readCsvTable(c.out + "/deviation_table.csv");
  const CorrectionModel cruise_model = recommendedModel(run);
  std::map<int, std::size_t> row_of;
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i)
    row_of[static_cast<int>(run.stations.number(i, "station"))] = i;
  const std::pair<const char*, CorrectionModel> columns[] = {
      {"joint_correction_deg", CorrectionModel::kJoint},
      {"hard_iron_correction_deg", CorrectionModel::kHardIron},
      {"deviation_card_correction_deg", CorrectionModel::kDeviationCard},
      {"five_term_correction_deg", CorrectionModel::kFiveTerm}};
  std::map<std::string, int> compared;
  std::set<std::string> recommended;
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    const int station = static_cast<int>(table.number(k, "station"));
    ASSERT_TRUE(row_of.count(station)) << station;
    const std::size_t row = row_of[station];
    const double th = table.number(k, "measured_heading_deg");
    for (const auto& [column, model] : columns) {
      HeadingModel h;
      if (!stationCorrection(run.stations, row, model, &h)) {
        EXPECT_TRUE(std::isnan(table.number(k, column))) << column << " station " << station;
        continue;
      }
      EXPECT_NEAR(table.number(k, column), h.correction(th), 2e-3) << column << " station " << station << " at " << th;
      ++compared[column];
    }
    const CorrectionModel rec = stationRecommendedModel(run, row, cruise_model);
    EXPECT_EQ(table.text(k, "recommended_model"), run.stations.text(row, "best_model"));
    recommended.insert(table.text(k, "recommended_model"));
    HeadingModel h;
    ASSERT_TRUE(stationCorrection(run.stations, row, rec, &h)) << station;
    EXPECT_NEAR(table.number(k, "recommended_correction_deg"), h.correction(th), 2e-3)
        << "station " << station << " at " << th << " (" << correctionModelName(rec) << ")";
  }
  for (const auto& [column, model] : columns) EXPECT_GT(compared[column], 0) << column;
  EXPECT_EQ(table.rows.size(), 36 * run.stations.rows.size());
  EXPECT_FALSE(recommended.count(""));
}

// ldeo_deviation_table.m, applied as LDEO_IX's misc_fix_compass.m does
// (the table interpolated linearly at the measured heading, the velocity
// turned clockwise by it), turns a velocity as the recommended model
// rebuilt from stations.csv does, w exp(-iC), to the interpolation error of
// a 5-degree table; stations without a recommended model have no case.
TEST(LdeoDeviationTable, AppliedAsLdeoIxDoesItIsTheRecommendedCorrection) {
  const CardCruise& c = cardCruise();
  const RunOutputFolder run = readRunOutputFolder(c.out);
  const CorrectionModel cruise_model = recommendedModel(run);
  std::ifstream m(c.out + "/ldeo_deviation_table.m");
  ASSERT_TRUE(m.good());
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> tables;
  std::string line;
  int station = -1;
  while (std::getline(m, line)) {
    if (line.rfind("  case ", 0) == 0) station = std::stoi(line.substr(7));
    if (line.rfind("    t = [", 0) != 0) continue;
    std::string second;
    ASSERT_TRUE(std::getline(m, second));
    std::istringstream h(line.substr(9)), v(second.substr(0, second.find(']')));
    double x;
    while (h >> x) tables[station].first.push_back(x);
    while (v >> x) tables[station].second.push_back(x);
  }
  double worst = 0;
  int with_best = 0;
  for (std::size_t row = 0; row < run.stations.rows.size(); ++row) {
    const int number = static_cast<int>(run.stations.number(row, "station"));
    HeadingModel model;
    const bool has = !run.stations.text(row, "best_model").empty() &&
                     stationCorrection(run.stations, row,
                                       stationRecommendedModel(run, row, cruise_model), &model);
    ASSERT_EQ(tables.count(number) == 1, has) << "station " << number;
    if (!has) continue;
    ++with_best;
    const auto& [heading, dev] = tables[number];
    ASSERT_EQ(heading.size(), 73u);
    ASSERT_EQ(dev.size(), 73u);
    EXPECT_EQ(heading.front(), 0);
    EXPECT_EQ(heading.back(), 360);
    for (double th = 0.35; th < 360; th += 0.7) {
      const std::size_t k = static_cast<std::size_t>(th / 5);
      const double f = (th - heading[k]) / 5, c_ldeo = dev[k] + f * (dev[k + 1] - dev[k]);
      const Complex w(0.3, -0.1);
      const Complex ldeo = w * std::polar(1.0, -c_ldeo * kDegToRad);  // uvrot: clockwise
      const Complex ours = w * std::polar(1.0, -model.correction(th) * kDegToRad);
      worst = std::max(worst, std::abs(std::arg(ldeo / ours)) * kRadToDeg);
    }
  }
  EXPECT_GT(with_best, 0);
  EXPECT_LT(worst, 0.1) << "deg: a 5-degree table's linear interpolation";
}

// corrected.nc names, per station, the model its *_recommended variables
// carry: stations.csv's best_model (the card cruise, where the card is
// recommended in some segments and not in others).
TEST(CorrectedNetcdf, NamesTheRecommendedModelPerStation) {
  const CardCruise& c = cardCruise();
  const RunOutputFolder run = readRunOutputFolder(c.out);
  netCDF::NcFile nc(c.out + "/corrected.nc", netCDF::NcFile::read);
  for (const char* v : {"u_recommended", "v_recommended", "ladcp_u_recommended", "recommended_model"})
    EXPECT_FALSE(nc.getVar(v).isNull()) << v;
  const std::size_t n = nc.getDim("station").getSize();
  ASSERT_EQ(n, run.stations.rows.size());
  std::vector<char*> names(n);
  nc.getVar("recommended_model").getVar(names.data());
  std::set<std::string> seen;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(std::string(names[i]), run.stations.text(i, "best_model")) << "row " << i;
    seen.insert(names[i]);
  }
  nc_free_string(n, names.data());
  EXPECT_FALSE(seen.count(""));
  std::string title;
  nc.getAtt("title").getValues(title);
  EXPECT_NE(title.find("recommended model"), std::string::npos) << title;
}

// A skipped station (26 of the demo cruise, outside every segment) is not
// in corrected.nc: recommended_model follows the file's stations, not the
// run's (until 2026-12-25 every name from station 26 on was one place off).
TEST(CorrectedNetcdf, RecommendedModelFollowsTheFilesStationsPastASkippedOne) {
  std::ifstream in(compasscal_test::sourceDir() + "/configs/demo.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string kvh = "{name: KVH, stations: [26, 40]}";
  ASSERT_NE(yaml.find(kvh), std::string::npos);
  yaml.replace(yaml.find(kvh), kvh.size(), "{name: KVH, stations: [27, 40]}");
  const std::string dir = compasscal_test::tempFolder("corrected_skipped");
  CruiseConfig config = cruiseConfigFromText(yaml, dir + "/demo.yaml", dir);
  const CruiseResult R = runCruise(config, RunOptions{});
  writeRunOutputs(R, dir + "/out");
  std::vector<std::string> expected;  // best_model of the fitted stations, in order
  int skipped = 0;
  for (const StationResult& st : R.stations) {
    skipped += st.skipped;
    if (st.in_joint) expected.push_back(st.best.ok ? st.best.model : "");
  }
  ASSERT_EQ(skipped, 1);
  netCDF::NcFile nc(dir + "/out/corrected.nc", netCDF::NcFile::read);
  const std::size_t n = nc.getDim("station").getSize();
  ASSERT_EQ(n, expected.size());
  std::vector<char*> names(n);
  nc.getVar("recommended_model").getVar(names.data());
  std::vector<int> numbers(n);
  nc.getVar("station").getVar(numbers.data());
  std::set<std::string> models;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(std::string(names[i]), expected[i]) << "station " << numbers[i];
    models.insert(names[i]);
  }
  nc_free_string(n, names.data());
  EXPECT_GE(models.size(), 2u) << "(the check needs segments recommending different models)";
  std::vector<char*> casts(3);
  nc.getVar("cast_name").getVar(casts.data());
  EXPECT_EQ(std::string(casts[0]) + " " + casts[1] + " " + casts[2], "down up mean");
  nc_free_string(3, casts.data());
}

TEST(ApplyCorrection, UnknownModelIsRefusedNamingTheValidOnes) {
  ApplyOptions opt;
  try {
    opt.setModel("cardd");
    FAIL() << "accepted an unknown model";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'cardd'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("recommended"), std::string::npos) << msg;
    for (CorrectionModel m : correctionModels())
      EXPECT_NE(msg.find(correctionModelName(m)), std::string::npos) << msg;
  }
  // every name and alias the message offers is accepted
  for (CorrectionModel m : correctionModels()) {
    opt.setModel(correctionModelName(m));
    EXPECT_TRUE(opt.model_given);
    EXPECT_EQ(opt.model, m);
  }
  opt.setModel("recommended");
  EXPECT_FALSE(opt.model_given);
  // stations.csv's best_model values are the model choice's names
  for (const char* best : {"constant", "sinusoid", "hard_iron", "deviation_card", "five_term"}) {
    CorrectionModel m;
    EXPECT_TRUE(parseCorrectionModel(best, &m)) << best;
  }
}

// A simulated cruise large enough for the model choice draws it, and the
// report's model-choice table names every candidate of summary.json.
TEST(CruiseReport, ModelChoiceFigureAndTable) {
  REQUIRE_SHARED();
  const CardCruise& cc = cardCruise();
  const RunOutputFolder run = readRunOutputFolder(cc.out);
  ASSERT_FALSE(run.summary.model_choice.empty());
  bool evidence = false;
  for (const auto& e : run.summary.step_evidence) evidence |= stepIdentified(e);
  EXPECT_TRUE(evidence) << "the walks' steps are chosen by their evidence by default";
  const Image im = decodePng(fileBytes(cc.out + "/figures/model_choice.png"));
  ASSERT_TRUE(im.ok);
  EXPECT_GT(colouredPixels(im), 300);
  std::ifstream in(cc.out + "/report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  for (const auto& g : run.summary.model_choice) {
    ASSERT_GE(g.scores.size(), 5u) << g.segment;
    for (const auto& m : g.scores) EXPECT_NE(html.find("<td class=t>" + m.model), std::string::npos) << m.model;
    EXPECT_NE(html.find(g.recommended + " (recommended)"), std::string::npos) << g.segment;
  }
  // the summary's recommended model per segment where the segments differ
  std::set<std::string> recommended;
  for (const auto& g : run.summary.model_choice) recommended.insert(g.recommended);
  const std::size_t row = html.find("<th class=t>recommended model</th><td class=t>");
  ASSERT_NE(row, std::string::npos);
  const std::string cell = html.substr(row, html.find("</td>", row) - row);
  std::printf("[report] %s\n", cell.c_str());
  for (const auto& g : run.summary.model_choice) {
    if (recommended.size() > 1)
      EXPECT_NE(cell.find(g.segment + ": " + g.recommended), std::string::npos) << cell;
    else
      EXPECT_EQ(cell.find(": "), std::string::npos) << cell;
  }
  // a card recommended: its misfits and its terms are drawn
  EXPECT_TRUE(exists(cc.out + "/figures/misfit_recommended.png"));
  EXPECT_TRUE(exists(cc.out + "/figures/recommended_terms.png"));
}

namespace {
/// A copy of a run folder whose stations.csv has `value` in `column` at row
/// `row` (a hand edit), its report written again; the misfit figure's PNG.
Image misfitFigureWithEdit(const std::string& from, const std::string& tag, const char* column,
                           std::size_t row, const std::string& value) {
  const std::string dir = compasscal_test::tempFolder(tag);
  std::filesystem::copy(from, dir, std::filesystem::copy_options::recursive |
                                       std::filesystem::copy_options::overwrite_existing);
  CsvTable t = readCsvTable(dir + "/stations.csv");
  t.rows.at(row).at(static_cast<std::size_t>(t.column(column))) = value;
  std::ofstream out(dir + "/stations.csv", std::ios::trunc);
  auto line = [&out](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) out << (i ? "," : "") << csvField(cells[i]);
    out << "\n";
  };
  line(t.columns);
  for (const auto& r : t.rows) line(r);
  out.close();
  writeCruiseReport(dir, stationColumnAttributes());
  return decodePng(fileBytes(dir + "/figures/misfit_joint.png"));
}

/// Coloured pixels in a band of rows (fractions of the height from the top)
/// over the plot area's columns.
int colouredPixelsInRows(const Image& im, double from, double to) {
  int n = 0;
  for (int y = static_cast<int>(from * im.h); y < static_cast<int>(to * im.h); ++y)
    for (int x = im.w * 8 / 100; x < im.w * 72 / 100; ++x) {
      const std::uint8_t* p = &im.px[(static_cast<std::size_t>(y) * im.w + x) * im.channels];
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (hi - lo > 60) ++n;
    }
  return n;
}
}  // namespace

// A value beyond a misfit figure's shared scale (the 99th percentile; here
// a hand edit of stations.csv to 10 000 cm/s) is drawn at the edge of its
// panel, not left off the figure: the band just inside the top panel's top
// edge has more coloured pixels than with that value empty.  (The legend
// counts it, "1 beyond ±M cm/s, drawn at the edge"; seen, not asserted.)
TEST(CruiseReport, MisfitBeyondTheScaleIsDrawnAtTheEdge) {
  REQUIRE_SHARED();
  const CardCruise& cc = cardCruise();
  const Image far = misfitFigureWithEdit(cc.out, "edge_far", "down_joint_du_cm_s", 2, "10000");
  const Image none = misfitFigureWithEdit(cc.out, "edge_none", "down_joint_du_cm_s", 2, "");
  ASSERT_TRUE(far.ok && none.ok);
  ASSERT_EQ(far.h, none.h);
  // the top panel spans 0.53-0.90 of the page upwards: rows 0.10-0.47 of
  // the height from the top; its top edge's band
  const int at_edge = colouredPixelsInRows(far, 0.10, 0.125);
  const int without = colouredPixelsInRows(none, 0.10, 0.125);
  EXPECT_GT(at_edge, without + 20) << at_edge << " against " << without;
}

// The figures drawn on two processes (the default) are those drawn in one,
// byte for byte (each SVG's cairo surface id aside: a counter of the
// process that drew it), and every figure of the list is there.
TEST(CruiseReport, FiguresAreTheSameDrawnInOneProcessOrTwo) {
  REQUIRE_SHARED();
  const CardCruise& cc = cardCruise();
  auto drawn = [&](const std::string& tag, int processes) {
    const std::string dir = compasscal_test::tempFolder(tag);
    std::filesystem::copy(cc.out, dir, std::filesystem::copy_options::recursive |
                                           std::filesystem::copy_options::overwrite_existing);
    std::filesystem::remove_all(dir + "/figures");
    FigureOptions opt;
    opt.processes = processes;
    const std::vector<FigureFile> files = writeFigures(readRunOutputFolder(dir), opt);
    std::map<std::string, std::string> bytes;
    const std::regex surface("<g id=\"surface[0-9]+\">");
    auto text = [&](const std::string& path) {
      const std::vector<std::uint8_t> b = fileBytes(dir + "/" + path);
      return std::string(b.begin(), b.end());
    };
    for (const FigureFile& f : files) {
      bytes[f.png] = text(f.png);
      bytes[f.svg] = std::regex_replace(text(f.svg), surface, "<g id=\"surface\">");
    }
    return bytes;
  };
  const auto one = drawn("figures_one", 1);
  // (a second thread would keep the drawing in this process: no split tested)
  ASSERT_EQ(threadsOfThisProcess(), 1);
  const auto two = drawn("figures_two", 2);
  ASSERT_GE(one.size(), 16u);
  ASSERT_EQ(one.size(), two.size());
  for (const auto& kv : one) {
    ASSERT_TRUE(two.count(kv.first)) << kv.first;
    EXPECT_GT(kv.second.size(), 1000u) << kv.first;
    EXPECT_TRUE(kv.second == two.at(kv.first)) << kv.first;
  }
  FigureOptions bad;
  bad.processes = 0;
  EXPECT_THROW(writeFigures(readRunOutputFolder(cc.out), bad), std::invalid_argument);
}

// The compass comparison's curve per segment (compass_comparison_curve.h)
// against a closed form: bins made from known coefficients, each segment's
// own, with the difference near ±180° wrapped as LDEO_IX writes it; the
// harmonics follow the sectors the bins fill.
TEST(CompassComparisonCurve, EachSegmentsHarmonicsFromItsBins) {
  CsvTable stations, comparison;
  stations.columns = {"station", "segment"};
  stations.rows = {{"1", "A"}, {"2", "A"}, {"3", "B"}, {"4", "C"}, {"5", "D"}};
  comparison.columns = {"station", "down_heading_deg", "pairs", "up_minus_down_deg"};
  auto y = [](double c, double a1, double b1, double a2, double b2, double th) {
    const double t = th * kDegToRad;
    return c + a1 * std::cos(t) + b1 * std::sin(t) + a2 * std::cos(2 * t) + b2 * std::sin(2 * t);
  };
  auto wrapped = [](double v) { return std::remainder(v, 360.0); };
  auto add = [&](int station, double th, double v, int pairs) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", wrapped(v));
    comparison.rows.push_back({std::to_string(station), std::to_string(th), std::to_string(pairs), buf});
  };
  for (int b = 0; b < 36; ++b) {
    const double th = 10.0 * b + 5;
    // A: -96 deg mount, both harmonics, over two stations of different weights
    add(1 + b % 2, th, y(-96, 1.5, -2.0, 3.0, 1.0, th), 10 + b);
    // B: near 180 deg, so that the written values wrap
    add(3, th, y(178, 4.0, 1.0, 0, 0, th), 20);
  }
  for (int b = 0; b < 12; ++b) add(4, 10.0 * b + 5, y(-10, 2.0, 0.5, 5.0, 0, 10.0 * b + 5), 15);
  for (int b = 0; b < 5; ++b) add(5, 10.0 * b + 5, 3.0, 15);
  comparison.rows.push_back({"5", "55", "0", "99"});    // no pairs: left out
  comparison.rows.push_back({"5", "65", "12", "nan"});  // no difference: left out
  const std::vector<ComparisonCurve> c = compassComparisonCurves(comparison, stations);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].segment, "A");
  EXPECT_EQ(c[0].harmonics, 2);
  EXPECT_EQ(c[0].sectors, 36);
  EXPECT_NEAR(c[0].constant_deg, -96, 1e-5);
  EXPECT_NEAR(c[0].a1_deg, 1.5, 1e-5);
  EXPECT_NEAR(c[0].b1_deg, -2.0, 1e-5);
  EXPECT_NEAR(c[0].a2_deg, 3.0, 1e-5);
  EXPECT_NEAR(c[0].b2_deg, 1.0, 1e-5);
  EXPECT_NEAR(c[0].at(100), y(-96, 1.5, -2.0, 3.0, 1.0, 100), 1e-5);
  EXPECT_EQ(c[1].segment, "B");
  EXPECT_NEAR(c[1].constant_deg, 178, 1e-5);  // unwrapped, not a mean of +-180
  EXPECT_NEAR(c[1].a1_deg, 4.0, 1e-5);
  EXPECT_NEAR(c[1].a2_deg, 0.0, 1e-5);
  for (double v : c[1].up_minus_down_deg) EXPECT_LT(std::fabs(v - 178), 10);
  // C: 12 sectors (110 deg) hold only the first harmonic, which then
  // absorbs what it can of the second: only the count is checked
  EXPECT_EQ(c[2].sectors, 12);
  EXPECT_EQ(c[2].harmonics, 1);
  EXPECT_EQ(c[2].a2_deg, 0.0);
  // D: 5 sectors: the weighted mean alone
  EXPECT_EQ(c[3].harmonics, 0);
  EXPECT_EQ(c[3].heading_deg.size(), 5u);
  EXPECT_NEAR(c[3].constant_deg, 3.0, 1e-9);
  EXPECT_EQ(c[3].at(200), c[3].constant_deg);
}

namespace {

/// A copy of run folder `from` (its files only) in `to`.
void copyRun(const std::string& from, const std::string& to) {
  std::filesystem::create_directories(to);
  for (const auto& e : std::filesystem::directory_iterator(from))
    if (e.is_regular_file()) std::filesystem::copy_file(e.path(), to + "/" + e.path().filename().string());
}

/// Apply's error for `config` from `from` into a folder that must stay absent.
std::string applyError(const CruiseConfig& config, const std::string& from, const std::string& out,
                       const std::string& model = "") {
  ApplyOptions opt;
  opt.from_folder = from;
  opt.out_folder = out;
  if (!model.empty()) opt.setModel(model);
  const std::string e = compasscal_test::errorOf([&] { applyCorrection(config, opt); });
  EXPECT_FALSE(exists(out)) << "written despite: " << e;
  return e;
}

}  // namespace

// apply refuses, before writing anything: its own output as input (by its
// config's comment, or by its corrections.csv beside the PD0 files' folder
// when the config was rewritten elsewhere), a run of the corrected copy
// (cruise NAME_corrected), a run whose cast times are two years off the PD0
// files' (another cruise's fit; 3 h off is accepted), and stations.csv
// cells edited by hand (a value too large, text, nan, an unknown
// best_model), each error naming the file, the station, the column and the
// value.  Before, each was applied without a word.
TEST(ApplyCorrection, RefusesItsOwnOutputAnotherCastsFitAndEditedCells) {
  REQUIRE_SHARED();
  const std::string dir = simulateRaw("apply_guards", Pd0Coordinates::Beam, false);
  const std::string out1 = dir + "/out1";
  runInto(dir + "/cruise.yaml", out1);
  const CruiseConfig raw = readCruiseConfig(dir + "/cruise.yaml");
  ApplyOptions opt;
  opt.from_folder = out1;
  opt.out_folder = dir + "/applied";
  const ApplyReport ap = applyCorrection(raw, opt);

  std::string e = applyError(readCruiseConfig(ap.cruise_yaml), out1, dir + "/twice");
  EXPECT_NE(e.find("is the output of `compasscal apply`"), std::string::npos) << e;
  // the same config without its comment, elsewhere, naming the corrected files
  std::ifstream in(ap.cruise_yaml);
  std::string yaml, line;
  while (std::getline(in, line))
    if (line.rfind("#", 0) != 0) yaml += line + "\n";
  for (std::size_t at = yaml.find(" ladcp/"); at != std::string::npos; at = yaml.find(" ladcp/", at + 1))
    yaml.replace(at + 1, 6, std::filesystem::absolute(dir + "/applied/ladcp/").string());
  std::filesystem::create_directories(dir + "/elsewhere");
  std::ofstream(dir + "/elsewhere/cruise.yaml") << yaml;
  e = applyError(readCruiseConfig(dir + "/elsewhere/cruise.yaml"), out1, dir + "/twice");
  EXPECT_NE(e.find("(" + dir + "/applied/corrections.csv begins with"), std::string::npos) << e;

  // a run of the corrected copy
  copyRun(out1, dir + "/of_copy");
  std::ifstream sj(dir + "/of_copy/summary.json");
  std::string json((std::istreambuf_iterator<char>(sj)), {});
  const std::string name = "\"cruise\": \"" + raw.cruise + "\"";
  ASSERT_NE(json.find(name), std::string::npos);
  json.replace(json.find(name), name.size(), "\"cruise\": \"" + raw.cruise + "_corrected\"");
  std::ofstream(dir + "/of_copy/summary.json") << json;
  e = applyError(raw, dir + "/of_copy", dir + "/a_copy");
  EXPECT_NE(e.find("is a run of the corrected copy"), std::string::npos) << e;

  // cast times two years (another cruise) and 3 h (accepted) off
  const RunOutputFolder run = readRunOutputFolder(out1);
  const std::string first_station = run.stations.text(0, "station");
  const double t0 = parseIsoTime(run.stations.text(0, "time"));
  for (double shift_s : {2 * 365.25 * 86400.0, 3 * 3600.0}) {
    const std::string late = dir + "/late" + std::to_string(static_cast<int>(shift_s));
    copyRun(out1, late);
    editCsvColumn(late + "/stations.csv", "time",
                  [&](const std::string& t) { return isoTime(parseIsoTime(t) + shift_s); });
    if (shift_s > 86400) {
      e = applyError(raw, late, late + "_applied");
      EXPECT_NE(e.find("station " + first_station + ": the cast in " + late + "/stations.csv starts at " +
                       isoTime(t0 + shift_s)),
                std::string::npos)
          << e;
      EXPECT_NE(e.find(raw.raw_stations[0].down), std::string::npos) << e;
    } else {
      opt.from_folder = late;
      opt.out_folder = late + "_applied";
      EXPECT_NO_THROW(applyCorrection(raw, opt));
    }
  }

  // hand-edited cells: every row's joint_a_deg, then an unknown best_model
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"1e308", "lies outside +-360 deg"},
      {"abc", "is not a number"},
      {"nan", "is not a finite number"},
      {"-inf", "is not a finite number"}};
  for (const auto& [value, problem] : edits) {
    const std::string ed = dir + "/edited_" + std::to_string(&value - &edits[0].first);
    copyRun(out1, ed);
    const std::string cell = value;  // (a structured binding cannot be captured in C++17)
    editCsvColumn(ed + "/stations.csv", "joint_a_deg", [&](const std::string&) { return cell; });
    e = applyError(raw, ed, ed + "_applied", "heading_dependent_joint");
    EXPECT_NE(e.find(ed + "/stations.csv: station " + first_station + " (line 2), column joint_a_deg: '" +
                     value + "' " + problem),
              std::string::npos)
        << e;
  }
  copyRun(out1, dir + "/edited_model");
  editCsvColumn(dir + "/edited_model/stations.csv", "best_model", [](const std::string&) { return "magic"; });
  e = applyError(raw, dir + "/edited_model", dir + "/edited_model_applied");
  EXPECT_NE(e.find("column best_model: 'magic' is no model"), std::string::npos) << e;

  // a closed-form constant beyond +-90 deg (implausible_constant) is no
  // heading offset: apply --model heading_independent copies that
  // station's files unchanged, says why, and corrections.csv leaves it out
  copyRun(out1, dir + "/edited_const");
  editCsvColumn(dir + "/edited_const/stations.csv", "const_deg", [](const std::string&) { return "150"; });
  ApplyOptions copt;
  copt.from_folder = dir + "/edited_const";
  copt.out_folder = dir + "/edited_const_applied";
  copt.setModel("heading_independent");
  const ApplyReport cr = applyCorrection(raw, copt);
  for (const AppliedFile& f : cr.files) EXPECT_EQ(f.model, "none") << f.input;
  ASSERT_FALSE(cr.warnings.empty());
  EXPECT_NE(cr.warnings[0].find("constant 150 deg lies beyond +-90 deg (implausible_constant)"),
            std::string::npos)
      << cr.warnings[0];
  std::ifstream corr(cr.corrections_csv);
  int rows = -1;  // (the header; its comment lines start with #)
  for (std::string l; std::getline(corr, l);) rows += !l.empty() && l[0] != '#';
  EXPECT_EQ(rows, 0);
}

namespace {

/// Append column `name` holding `value` in every row to the CSV file.
void addCsvColumn(const std::string& path, const std::string& name, const std::string& value) {
  std::ifstream in(path);
  std::string text;
  for (std::string l; std::getline(in, l);) text += l + (text.empty() ? "," + name : "," + value) + "\n";
  in.close();
  std::ofstream(path) << text;
}

/// Every up ensemble of `up` paired (same time within 2 s) with one of
/// `down`: the largest |up - down - mount_deg| (deg) of the recorded
/// headings, and the number of pairs.
double worstReferral(const std::string& down, const std::string& up, double mount_deg, int* pairs) {
  const Pd0File d = readPd0File(down), u = readPd0File(up);
  double worst = 0;
  *pairs = 0;
  std::size_t k = 0;
  for (const Pd0Ensemble& e : u.ensembles) {
    while (k + 1 < d.ensembles.size() &&
           std::fabs(d.ensembles[k + 1].time - e.time) <= std::fabs(d.ensembles[k].time - e.time))
      ++k;
    if (std::fabs(d.ensembles[k].time - e.time) > 2.0) continue;
    ++*pairs;
    worst = std::max(worst, std::fabs(wrap180(e.heading_deg - d.ensembles[k].heading_deg - mount_deg)));
  }
  return worst;
}

}  // namespace

// The up head referred to the corrected down head (no model of its own)
// takes the dual-head fit's mounting azimuth where stations.csv has one
// (mounting_deg, here written into the run's table: -93.5 +- 0.1), else the
// mean up - down heading of the pairs (what an up_compass: down run
// referred with); the corrected files' headings differ by exactly that
// (0.01 deg, the PD0 resolution), and the report says which.  Before, the
// pairs' mean was taken where the fit had measured the mounting (WS1501:
// -96.10 against -94.99 +- 0.22, a 0.13 deg constant left after a re-run).
TEST(ApplyCorrection, RefersTheUpHeadWithTheFittedMountingWhereTheRunHasOne) {
  REQUIRE_SHARED();
  const std::string dir = simulateRaw("apply_mounting", Pd0Coordinates::Beam, true);
  runInto(dir + "/cruise.yaml", dir + "/out1");
  const CruiseConfig config = readCruiseConfig(dir + "/cruise.yaml");
  const RunOutputFolder run = readRunOutputFolder(dir + "/out1");
  copyRun(dir + "/out1", dir + "/fitted");
  // (an up_compass: down run has no such columns; an up_compass: own run's
  // has them where its up head's own sinusoid is not identifiable, WS1501)
  ASSERT_FALSE(run.stations.has("mounting_deg"));
  addCsvColumn(dir + "/fitted/stations.csv", "mounting_deg", "-93.500");
  addCsvColumn(dir + "/fitted/stations.csv", "mounting_sd_deg", "0.100");
  for (const std::string from : {"out1", "fitted"}) {
    ApplyOptions opt;
    opt.from_folder = dir + "/" + from;
    opt.out_folder = dir + "/applied_" + from;
    const ApplyReport ap = applyCorrection(config, opt);
    ASSERT_EQ(ap.files.size(), 2 * config.raw_stations.size());
    for (std::size_t i = 0; i + 1 < ap.files.size(); i += 2) {
      const AppliedFile& down = ap.files[i];
      const AppliedFile& up = ap.files[i + 1];
      ASSERT_EQ(up.head, "up");
      EXPECT_EQ(up.model, "referred to the down head");
      double mount = -93.5;
      if (from == "out1") {
        const auto row = std::find_if(run.stations.rows.begin(), run.stations.rows.end(), [&](const auto& r) {
          return r[run.stations.column("station")] == std::to_string(up.station);
        });
        ASSERT_NE(row, run.stations.rows.end());
        mount = run.stations.number(row - run.stations.rows.begin(), "up_minus_down_heading_deg");
        EXPECT_NE(up.mounting.find("the mean up - down heading of the pairs"), std::string::npos) << up.mounting;
      } else {
        EXPECT_EQ(up.mounting, "mounting -93.50 +- 0.10 deg, the dual-head fit's");
      }
      int pairs = 0;
      EXPECT_LE(worstReferral(down.output, up.output, mount, &pairs), 0.011) << up.output;
      EXPECT_GT(pairs, static_cast<int>(up.ensembles * 9 / 10)) << up.output;
    }
  }
}

namespace {

/// exports.csv and ldeo_deviation_table.m of a raw run of `dir`, station
/// 0's closed-form constant set to 150 deg (beyond the plausible 90).
RunOutputFolder exportsWithImplausibleConstant(const std::string& dir, std::string* ldeo_m,
                                               CruiseResult* result) {
  CruiseConfig c = readCruiseConfig(dir + "/cruise.yaml");
  compasscal_test::withoutModelChoice(&c);
  *result = runCruise(c, RunOptions{});
  result->stations[0].constant.c_deg = 150.0;
  result->stations[0].constant.determined = true;
  writeRunOutputs(*result, dir + "/out");
  std::ifstream in(dir + "/out/ldeo_deviation_table.m");
  ldeo_m->assign((std::istreambuf_iterator<char>(in)), {});
  RunOutputFolder run;
  run.stations = readCsvTable(dir + "/out/exports.csv");  // (the table of interest)
  return run;
}

}  // namespace

// exports.csv: a station's closed-form constant beyond +-90 deg (its
// implausible_constant warning says "not a heading offset to apply") has no
// LDEO_IX, LADCPproc or CODAS offsets, the note says why (before: 150 deg
// offered as p.hdg_offset, -150 as CODAS angle_0); files in beam
// coordinates have a note on every row that LADCPproc's -c does nothing
// there (it acts in its earth-coordinates branch only), pointing to apply;
// earth-coordinate files none.  ldeo_deviation_table.m names each station's
// declination (not in C) and, for a dual-head run, that LDEO_IX's up-looker
// never receives the table's C (apply both files instead).
TEST(ToolExports, ImplausibleConstantHasNoOffsetsAndBeamFilesSayLadcpprocDoesNothing) {
  REQUIRE_SHARED();
  for (const bool beam : {true, false}) {
    const std::string dir = simulateRaw(beam ? "exports_beam" : "exports_earth",
                                        beam ? Pd0Coordinates::Beam : Pd0Coordinates::Earth, beam);
    std::string m;
    CruiseResult R;
    const CsvTable t = exportsWithImplausibleConstant(dir, &m, &R).stations;
    ASSERT_TRUE(t.has("note"));
    const std::string first = std::to_string(R.stations[0].number);
    int implausible = 0, noted = 0;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      const bool that = t.text(i, "station") == first && t.text(i, "model") == "heading_independent";
      if (that) {
        ++implausible;
        EXPECT_EQ(t.text(i, "c_deg"), "150.000");
        for (const char* col : {"ldeo_hdg_offset_deg", "ladcpproc_c", "codas_angle_0_deg",
                                "codas_angle_cos_H_deg", "codas_angle_sin_H_deg"})
          EXPECT_EQ(t.text(i, col), "") << col;
        EXPECT_EQ(t.text(i, "note").rfind("implausible_constant: not a heading offset to apply", 0), 0u);
        continue;
      }
      EXPECT_NE(t.text(i, "ladcpproc_c"), "");
      noted += t.text(i, "note") == "PD0 in beam coordinates: LADCPproc's -c acts on earth coordinates "
                                    "only (here it does nothing); correct the files with compasscal apply";
      if (!beam) {
        EXPECT_EQ(t.text(i, "note"), "") << i;
      }
    }
    EXPECT_EQ(implausible, 1);
    EXPECT_EQ(noted, beam ? static_cast<int>(t.rows.size()) - 1 : 0);
    EXPECT_EQ(formatExportsNote(R).empty(), !beam);
    EXPECT_EQ(m.find("DUAL-HEAD run (head: both)") != std::string::npos, beam) << m;
    EXPECT_NE(m.find("the declination not in it"), std::string::npos) << m;
    char decl[96];
    std::snprintf(decl, sizeof decl, "  case %d  %% declination %.2f deg\n", R.stations[0].number,
                  R.stations[0].declination_deg);
    EXPECT_NE(m.find(decl), std::string::npos) << m;
  }
}

namespace {
/// A text attribute of a netCDF variable ("" for the file's own with var
/// null, "(none)" where absent).
std::string ncText(const netCDF::NcFile& f, const std::string& var, const std::string& att) {
  std::string v = "(none)";
  if (var.empty()) {
    if (f.getAtts().count(att)) f.getAtt(att).getValues(v);
    return v;
  }
  const netCDF::NcVar x = f.getVar(var);
  if (x.isNull()) return "(no variable)";
  if (x.getAtts().count(att)) x.getAtt(att).getValues(v);
  return v;
}
}  // namespace

// The oceanographer's ncdump -h: corrected.nc had no featureType and no
// standard names, stations.nc said featureType point beside a time-series
// cf_role.  corrected.nc is CF profiles (orthogonal multidimensional: the
// station its profile_id, time/lat/lon/depth its coordinates); stations.nc
// stays points, which have no instance variable; a station number has no
// unit in either.  The variables keep their names.
TEST(CfMetadata, CorrectedNcIsProfilesAndStationsNcIsPoints) {
  const std::string dir = compasscal_test::tempFolder("cfmeta");
  compasscal_test::writeSmallSimulatedConfig(dir + "/c.yaml", "cf", 3);
  CruiseConfig c = readCruiseConfig(dir + "/c.yaml");
  compasscal_test::withoutModelChoice(&c);
  RunOptions opt;
  opt.profiles = true;
  writeRunOutputs(runCruise(c, opt), dir + "/out");
  writeStationsNetcdf(readCsvTable(dir + "/out/stations.csv"), stationColumnAttributes(), "cf",
                      dir + "/stations.nc");
  const netCDF::NcFile nc(dir + "/out/corrected.nc", netCDF::NcFile::read);
  const netCDF::NcFile sn(dir + "/stations.nc", netCDF::NcFile::read);
  struct Want {
    const netCDF::NcFile& file;
    const char *var, *att, *value;
  };
  const char* kEast = "eastward_sea_water_velocity";
  const char* kNorth = "northward_sea_water_velocity";
  const Want wants[] = {
      {nc, "", "featureType", "profile"}, {nc, "station", "cf_role", "profile_id"},
      {nc, "station", "units", "(none)"}, {nc, "time", "standard_name", "time"},
      {nc, "time", "axis", "T"}, {nc, "time", "calendar", "standard"},
      {nc, "lat", "standard_name", "latitude"}, {nc, "lon", "standard_name", "longitude"},
      {nc, "depth", "standard_name", "depth"}, {nc, "depth", "positive", "down"},
      {nc, "depth", "axis", "Z"}, {nc, "u", "standard_name", kEast},
      {nc, "u_orig", "standard_name", kEast}, {nc, "ladcp_u", "standard_name", kEast},
      {nc, "ladcp_u_orig", "standard_name", kEast}, {nc, "sadcp_u", "standard_name", kEast},
      {nc, "v", "standard_name", kNorth}, {nc, "v_orig", "standard_name", kNorth},
      {nc, "ladcp_v", "standard_name", kNorth}, {nc, "sadcp_v", "standard_name", kNorth},
      {nc, "u", "coordinates", "time lat lon depth"},
      {nc, "ladcp_v", "coordinates", "time lat lon"},
      {sn, "", "featureType", "point"}, {sn, "station", "cf_role", "(none)"},
      {sn, "station", "units", "(none)"}, {sn, "time", "standard_name", "time"},
      {sn, "lat", "standard_name", "latitude"}};
  for (const Want& w : wants)
    EXPECT_EQ(ncText(w.file, w.var, w.att), w.value) << w.var << ":" << w.att;
}
