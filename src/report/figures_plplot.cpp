// compasscal: the run's figures drawn with PLplot (its cairo driver: pngcairo
// and svgcairo).  The only translation unit that includes PLplot.  Every
// figure is built from the output folder's tables (output_tables.h), so
// `compasscal run` and `compasscal report OUT` draw the same figures
// (docs/design.md §9).
#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/io/atomic_file.h"
#include "compasscal/core/heading_model.h"
#include "compasscal/report/figures.h"
#include "compasscal/report/compass_comparison_curve.h"
#include "compasscal/report/process_split.h"

namespace compasscal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Character height relative to PLplot's default (3.5 mm; at the cairo
/// driver's 90 dpi that is ~12 px, readable at 100% on a laptop screen).
constexpr double kCharScale = 0.72;

// ---- colours of cmap0 (Okabe-Ito, readable by colour-blind readers)
enum Colour : PLINT {
  kWhite = 0, kBlack = 1, kBlue = 2, kOrange = 3, kGreen = 4, kVermillion = 5,
  kPurple = 6, kSky = 7, kGrey = 8, kShade = 9, kBand = 10, kYellow = 11,
};

void setPalette() {
  plscmap0n(16);
  plscol0(kWhite, 255, 255, 255);
  plscol0(kBlack, 0, 0, 0);
  plscol0(kBlue, 0, 114, 178);
  plscol0(kOrange, 230, 159, 0);
  plscol0(kGreen, 0, 158, 115);
  plscol0(kVermillion, 213, 94, 0);
  plscol0(kPurple, 204, 121, 167);
  plscol0(kSky, 86, 180, 233);
  plscol0(kGrey, 110, 110, 110);
  plscol0a(kShade, 0, 0, 0, 0.07);
  plscol0a(kBand, 86, 180, 233, 0.35);
  plscol0(kYellow, 240, 228, 66);
}

bool deviceAvailable(const char* name) {
  // plgDevs fills caller-owned arrays of at most n entries
  std::vector<const char*> menu_v(256), devs_v(256);
  const char** menu = menu_v.data();
  const char** devs = devs_v.data();
  int n = 256;
  plgDevs(&menu, &devs, &n);
  for (int i = 0; i < n; ++i)
    if (std::string(devs[i]) == name) return true;
  return false;
}

/// Throw unless the file PLplot wrote at tmp is whole: a PNG ending in its
/// IEND chunk, an SVG with its closing tag.  PLplot's cairo driver says
/// nothing when a write fails (a full disk left every figure 0 bytes).
void requireWholeFigure(const char* device, const std::string& tmp, const std::string& path) {
  std::ifstream in(tmp, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : -1;
  std::string tail(static_cast<std::size_t>(std::min<std::streamoff>(std::max<std::streamoff>(size, 0), 64)), '\0');
  if (size > 0) {
    in.seekg(size - static_cast<std::streamoff>(tail.size()));
    in.read(&tail[0], static_cast<std::streamsize>(tail.size()));
  }
  const bool png = std::string(device) == "pngcairo";
  const bool whole = png ? tail.size() >= 12 && tail.compare(tail.size() - 8, 4, "IEND") == 0
                         : tail.find("</svg>") != std::string::npos;
  if (!whole) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": the figure was not written whole (" + std::to_string(std::max<std::streamoff>(size, 0)) +
                             " bytes)" + fullDiskHint(path));
  }
}

/// One PLplot stream drawing one page into one file.
void renderPage(const char* device, const std::string& path, int w, int h,
                const std::function<void()>& draw) {
  if (!deviceAvailable(device))
    throw std::runtime_error(path + ": the PLplot driver '" + device +
                             "' is not installed (Debian package plplot-driver-cairo)");
  const std::string tmp = temporaryPathFor(path);
  PLINT stream = 0;
  plmkstrm(&stream);
  if (stream < 0) throw std::runtime_error(path + ": no free PLplot stream");
  plsdev(device);
  plsfnam(tmp.c_str());
  char geometry[64];
  std::snprintf(geometry, sizeof geometry, "%dx%d", w, h);
  plsetopt("geometry", geometry);
  plscolbg(255, 255, 255);
  plinit();
  setPalette();
  pladv(0);
  plschr(0, kCharScale);
  draw();
  plend1();
  requireWholeFigure(device, tmp, path);
  commitTemporary(tmp, path);
}

// ---- data helpers -------------------------------------------------------
bool finite(double x) { return std::isfinite(x); }

bool anyFinite(const std::vector<double>& v) {
  return std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

/// Runs of consecutive finite points (a line is broken where data are missing).
void forEachRun(const std::vector<double>& x, const std::vector<double>& y,
                const std::function<void(std::vector<PLFLT>&, std::vector<PLFLT>&)>& f) {
  std::vector<PLFLT> rx, ry;
  for (std::size_t i = 0; i <= x.size(); ++i) {
    const bool ok = i < x.size() && finite(x[i]) && finite(y[i]);
    if (ok) {
      rx.push_back(x[i]);
      ry.push_back(y[i]);
    } else if (!rx.empty()) {
      f(rx, ry);
      rx.clear();
      ry.clear();
    }
  }
}

/// Millimetres per world unit along x and y in the current viewport.
void millimetresPerWorld(double* per_x, double* per_y) {
  PLFLT sx0, sx1, sy0, sy1, vx0, vx1, vy0, vy1, wx0, wx1, wy0, wy1;
  plgspa(&sx0, &sx1, &sy0, &sy1);
  plgvpd(&vx0, &vx1, &vy0, &vy1);
  plgvpw(&wx0, &wx1, &wy0, &wy1);
  *per_x = (sx1 - sx0) * (vx1 - vx0) / (wx1 - wx0);
  *per_y = (sy1 - sy0) * (vy1 - vy0) / (wy1 - wy0);
}

/// A marker's outline about (0, 0) in units of the character height, the
/// size of the glyph of the same name in the legend's font (measured on
/// PLplot's cairo output): "•" a disc, "◆" a diamond, "▲" and "▼" triangles, "★" a
/// five-pointed star; "×" (drawn as two strokes) and any other glyph: empty.
std::vector<std::pair<double, double>> markerOutline(const std::string& glyph) {
  std::vector<std::pair<double, double>> o;
  const double pi = 3.14159265358979323846;
  auto ring = [&](int n, double radius, double turn, double inner) {
    for (int i = 0; i < n; ++i) {
      const double t = turn + 2 * pi * i / n;
      const double r = inner > 0 && i % 2 == 1 ? inner * radius : radius;
      o.emplace_back(r * std::cos(t), r * std::sin(t));
    }
  };
  if (glyph == "•") ring(10, 0.17, 0, 0);
  else if (glyph == "◆") ring(4, 0.5, 0, 0);
  else if (glyph == "▲") ring(3, 0.57, pi / 2, 0);
  else if (glyph == "▼") ring(3, 0.57, -pi / 2, 0);
  else if (glyph == "★") ring(10, 0.48, pi / 2, 0.42);
  return o;
}

/// Half the extent of the "×" marker's strokes, in character heights.
constexpr double kCrossHalf = 0.35;

/// Each point as a filled marker the size of `glyph` at character height
/// `char_mm` (polygons: PLplot lays a text glyph out through pango for each
/// point, which took a quarter of the figures' time); glyphs without an
/// outline as text.
void drawMarkers(const std::vector<PLFLT>& px, const std::vector<PLFLT>& py,
                 const std::string& glyph, double char_mm) {
  double per_x = 1, per_y = 1;
  millimetresPerWorld(&per_x, &per_y);
  const double rx = char_mm / per_x, ry = char_mm / per_y;
  const auto outline = markerOutline(glyph);
  if (!(std::isfinite(rx) && std::isfinite(ry) && rx > 0 && ry > 0) ||
      (outline.empty() && glyph != "×")) {
    // (no world window to size a polygon in, or a glyph without one)
    plstring(static_cast<PLINT>(px.size()), px.data(), py.data(), glyph.c_str());
    return;
  }
  if (glyph == "×") {
    plwidth(1.3);
    for (std::size_t i = 0; i < px.size(); ++i)
      for (int d : {1, -1}) {
        PLFLT lx[2] = {px[i] - kCrossHalf * rx, px[i] + kCrossHalf * rx};
        PLFLT ly[2] = {py[i] - d * kCrossHalf * ry, py[i] + d * kCrossHalf * ry};
        plline(2, lx, ly);
      }
    plwidth(1.0);
    return;
  }
  std::vector<PLFLT> mx(outline.size()), my(outline.size());
  for (std::size_t i = 0; i < px.size(); ++i) {
    for (std::size_t k = 0; k < outline.size(); ++k) {
      mx[k] = px[i] + rx * outline[k].first;
      my[k] = py[i] + ry * outline[k].second;
    }
    plfill(static_cast<PLINT>(mx.size()), mx.data(), my.data());
  }
}

/// The character height, mm, at a scale relative to the figures' own.
double characterHeightMm(double scale) {
  PLFLT def = 0, cur = 0;
  plgchr(&def, &cur);
  return cur * scale;
}

void drawLine(const std::vector<double>& x, const std::vector<double>& y, PLINT colour,
              double width = 2.0, PLINT style = 1) {
  plcol0(colour);
  plwidth(width);
  pllsty(style);
  const double char_mm = characterHeightMm(1.0);
  forEachRun(x, y, [char_mm](std::vector<PLFLT>& rx, std::vector<PLFLT>& ry) {
    if (rx.size() == 1)
      drawMarkers(rx, ry, "•", char_mm);
    else
      plline(static_cast<PLINT>(rx.size()), rx.data(), ry.data());
  });
  pllsty(1);
  plwidth(1.0);
}

/// Points (missing ones left out) as markers of a glyph's shape.
void drawPoints(const std::vector<double>& x, const std::vector<double>& y, PLINT colour,
                const char* glyph = "•", double scale = 1.0) {
  plcol0(colour);
  std::vector<PLFLT> px, py;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (finite(x[i]) && finite(y[i])) {
      px.push_back(x[i]);
      py.push_back(y[i]);
    }
  if (px.empty()) return;
  drawMarkers(px, py, glyph, characterHeightMm(scale));
}

/// Filled band between lo and hi (broken where missing).
void drawBand(const std::vector<double>& x, const std::vector<double>& lo,
              const std::vector<double>& hi, PLINT colour) {
  plcol0(colour);
  std::vector<double> xs, l, h;
  auto flush = [&]() {
    if (xs.size() >= 2) {
      std::vector<PLFLT> px(xs.begin(), xs.end()), py(l.begin(), l.end());
      for (std::size_t i = xs.size(); i-- > 0;) {
        px.push_back(xs[i]);
        py.push_back(h[i]);
      }
      plfill(static_cast<PLINT>(px.size()), px.data(), py.data());
    }
    xs.clear();
    l.clear();
    h.clear();
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (finite(x[i]) && finite(lo[i]) && finite(hi[i])) {
      xs.push_back(x[i]);
      l.push_back(lo[i]);
      h.push_back(hi[i]);
    } else {
      flush();
    }
  }
  flush();
}

void drawErrorBars(const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<double>& half, PLINT colour) {
  plcol0(colour);
  std::vector<PLFLT> px, lo, hi;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (finite(x[i]) && finite(y[i]) && finite(half[i])) {
      px.push_back(x[i]);
      lo.push_back(y[i] - half[i]);
      hi.push_back(y[i] + half[i]);
    }
  if (!px.empty()) plerry(static_cast<PLINT>(px.size()), px.data(), lo.data(), hi.data());
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!finite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void add(const std::vector<double>& v) {
    for (double x : v) add(x);
  }
  bool ok() const { return lo <= hi; }
  /// Padded by a fraction; a degenerate or empty range becomes +-1 around it.
  Range padded(double frac = 0.06) const {
    Range r = *this;
    if (!ok()) return Range{-1, 1};
    double d = hi - lo;
    if (d <= 0) d = std::max(1.0, std::fabs(hi));
    r.lo -= frac * d;
    r.hi += frac * d;
    return r;
  }
};

/// Symmetric range covering the 99th percentile of |v| (outliers clipped).
Range symmetricRange(const std::vector<double>& v) {
  std::vector<double> a;
  for (double x : v)
    if (finite(x)) a.push_back(std::fabs(x));
  if (a.empty()) return Range{-1, 1};
  std::sort(a.begin(), a.end());
  const double m = std::max(1.0, 1.1 * a[static_cast<std::size_t>(0.99 * (a.size() - 1))]);
  return Range{-m, m};
}

// ---- the station axis: numbers and segments ------------------------------
struct SegmentSpan {
  std::string name;
  double first = 0, last = 0;  // station numbers
};

struct StationAxis {
  std::vector<double> station;
  std::vector<int> segment_of_row;  // index into segments
  std::vector<SegmentSpan> segments;
  double lo = 0, hi = 1;
  /// The closest two stations' spacing (1 for consecutive numbers, or when
  /// there are fewer than two): the axis is padded, segments are bounded
  /// and bars are drawn in this unit, so that stations numbered far apart
  /// show as consecutive ones do.
  double unit = 1;
};

/// The closest spacing of distinct finite station numbers; 1 if none.
double closestSpacing(std::vector<double> st) {
  st.erase(std::remove_if(st.begin(), st.end(), [](double x) { return !std::isfinite(x); }),
           st.end());
  std::sort(st.begin(), st.end());
  double spacing = 0;
  for (std::size_t i = 1; i < st.size(); ++i)
    if (st[i] > st[i - 1] && (spacing == 0 || st[i] - st[i - 1] < spacing)) spacing = st[i] - st[i - 1];
  return spacing > 0 ? spacing : 1;
}

StationAxis stationAxis(const CsvTable& t) {
  StationAxis a;
  a.station = t.numbers("station");
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const std::string& g = t.text(i, "segment");
    const double s = a.station[i];
    if (a.segments.empty() || a.segments.back().name != g)
      a.segments.push_back({g, s, s});
    else
      a.segments.back().last = s;
    a.segment_of_row.push_back(static_cast<int>(a.segments.size()) - 1);
  }
  a.unit = closestSpacing(a.station);
  Range r;
  r.add(a.station);
  a.lo = r.ok() ? r.lo - 0.8 * a.unit : 0;
  a.hi = r.ok() ? r.hi + 0.8 * a.unit : 1;
  if (a.hi - a.lo < 4 * a.unit) {
    a.lo -= 2 * a.unit;
    a.hi += 2 * a.unit;
  }
  return a;
}

/// x (stations) and y with a gap (NaN) at every change of compass segment,
/// so that lines and bands are not drawn across an instrument change.
struct Broken {
  std::vector<double> x, y;
};
Broken broken(const StationAxis& a, const std::vector<double>& y) {
  Broken b;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (i > 0 && a.segment_of_row[i] != a.segment_of_row[i - 1]) {
      b.x.push_back(kNaN);
      b.y.push_back(kNaN);
    }
    b.x.push_back(a.station[i]);
    b.y.push_back(y[i]);
  }
  return b;
}
/// A station alone in its segment (no finite neighbour there) has no band
/// to draw: its ±2σ as an error bar instead.
void drawLoneErrorBars(const StationAxis& ax, const std::vector<double>& y,
                       const std::vector<double>& sd, PLINT colour) {
  std::vector<double> two_sd(sd.size());
  for (std::size_t i = 0; i < sd.size(); ++i) {
    const bool alone = (i == 0 || ax.segment_of_row[i - 1] != ax.segment_of_row[i] ||
                        !finite(y[i - 1])) &&
                       (i + 1 == sd.size() || ax.segment_of_row[i + 1] != ax.segment_of_row[i] ||
                        !finite(y[i + 1]));
    two_sd[i] = alone ? 2 * sd[i] : kNaN;
  }
  drawErrorBars(ax.station, y, two_sd, colour);
}

void drawSegmentLine(const StationAxis& a, const std::vector<double>& y, PLINT colour,
                     double width = 2.0, PLINT style = 1) {
  const Broken b = broken(a, y);
  drawLine(b.x, b.y, colour, width, style);
}

struct Viewport {
  double x0, x1, y0, y1;  // normalized subpage coordinates
};

/// Axes of one panel: viewport, world window, box with ticks, labels.
void axes(const Viewport& vp, double xlo, double xhi, double ylo, double yhi, const char* xlabel,
          const char* ylabel, const char* xopt = "bcnst", const char* yopt = "bcnstv") {
  // a range without data (NaN: e.g. no SADCP, so no misfits) or of no width
  // would make PLplot draw ticks without end; nor may it be narrower than
  // a millionth of its values' size (1e20 +- 0.5 is 1e20: PLplot's tick
  // spacing then underflows and it exits the process, "pldtik: magnitude
  // of specified tick spacing is much too small")
  auto sane = [](double* lo, double* hi) {
    if (!std::isfinite(*lo) || !std::isfinite(*hi)) *lo = 0, *hi = 1;
    const double size = std::max({1.0, std::fabs(*lo), std::fabs(*hi)});
    if (!(*hi - *lo > 1e-6 * size)) {
      const double half = std::max(0.5, 1e-6 * size);
      *lo -= half;
      *hi += half;
    }
  };
  sane(&xlo, &xhi);
  sane(&ylo, &yhi);
  plvpor(vp.x0, vp.x1, vp.y0, vp.y1);
  plwind(xlo, xhi, ylo, yhi);
  plcol0(kBlack);
  plwidth(1.0);
  plbox(xopt, 0, 0, yopt, 0, 0);
  if (xlabel && *xlabel) plmtex("b", 3.0, 0.5, 0.5, xlabel);
  if (ylabel && *ylabel) plmtex("l", 4.2, 0.5, 0.5, ylabel);
}

/// Compass segments shaded (every other one) and, with label, named at the top.
void shadeSegments(const StationAxis& a, double ylo, double yhi, bool label = true) {
  if (a.segments.size() < 2) return;
  for (std::size_t g = 0; g < a.segments.size(); ++g) {
    const SegmentSpan& s = a.segments[g];
    if (g % 2 == 0) {
      plcol0(kShade);
      const double h = 0.5 * a.unit;
      PLFLT x[4] = {s.first - h, s.last + h, s.last + h, s.first - h};
      PLFLT y[4] = {ylo, ylo, yhi, yhi};
      plfill(4, x, y);
    }
    if (!label) continue;
    plcol0(kGrey);
    plschr(0, 0.8 * kCharScale);
    plptex(0.5 * (s.first + s.last), yhi - 0.06 * (yhi - ylo), 1, 0, 0.5, s.name.c_str());
    plschr(0, kCharScale);
  }
}

/// Segment names above the current panel (for panels too full to name them inside).
void nameSegmentsAbove(const StationAxis& a) {
  if (a.segments.size() < 2) return;
  plcol0(kGrey);
  plschr(0, 0.8 * kCharScale);
  for (const SegmentSpan& s : a.segments)
    plmtex("t", 0.9, (0.5 * (s.first + s.last) - a.lo) / (a.hi - a.lo), 0.5, s.name.c_str());
  plschr(0, kCharScale);
}

/// A vertical line at every change of compass segment, y from ylo to yhi.
void segmentBoundaries(const StationAxis& a, double ylo, double yhi) {
  plcol0(kGrey);
  plwidth(1.5);
  for (std::size_t g = 1; g < a.segments.size(); ++g)
    pljoin(a.segments[g].first - 0.5 * a.unit, ylo, a.segments[g].first - 0.5 * a.unit, yhi);
  plwidth(1.0);
}

void zeroLine(double xlo, double xhi) {
  plcol0(kGrey);
  pllsty(2);
  pljoin(xlo, 0, xhi, 0);
  pllsty(1);
}

/// A legend entry: a line, a glyph, or both.
struct Key {
  std::string text;
  PLINT colour;
  bool line;
  std::string glyph;  // "" for none
  double width = 2.0;
  PLINT style = 1;
};

/// Legend outside the current viewport, on its right.
void legend(const std::vector<Key>& keys) {
  if (keys.empty()) return;
  const PLINT n = static_cast<PLINT>(keys.size());
  std::vector<PLINT> opt(n), text_col(n, kBlack), line_col(n), line_sty(n), sym_col(n), sym_num(n, 1);
  std::vector<PLFLT> line_w(n), sym_scale(n, 0.6);
  std::vector<const char*> text(n), sym(n);
  for (PLINT i = 0; i < n; ++i) {
    const Key& k = keys[i];
    opt[i] = (k.line ? PL_LEGEND_LINE : 0) | (k.glyph.empty() ? 0 : PL_LEGEND_SYMBOL);
    if (opt[i] == 0) opt[i] = PL_LEGEND_NONE;
    line_col[i] = k.colour;
    sym_col[i] = k.colour;
    line_sty[i] = k.style;
    line_w[i] = k.width;
    text[i] = k.text.c_str();
    sym[i] = k.glyph.empty() ? "" : k.glyph.c_str();
  }
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           PL_POSITION_OUTSIDE | PL_POSITION_RIGHT, 0.015, 0.0, 0.05, kWhite,
           kBlack, 1, 0, 0, n, opt.data(), 0.6, 0.62, 2.0, 0.0, text_col.data(), text.data(),
           nullptr, nullptr, nullptr, nullptr, line_col.data(), line_sty.data(), line_w.data(),
           sym_col.data(), sym_scale.data(), sym_num.data(), sym.data());
}

/// The key of the heading histogram's shade below its legend, in the
/// figure's coordinates vp: the share of a cast's ensembles in a 10° bin
/// as a multiple of a uniform spread's 1/36, from 0 to 4 (and beyond,
/// drawn as 4: the darkest), in the colours plcol1(0.15 + 0.85 x / 4) the histogram uses.
void shadeScale(const Viewport& vp) {
  constexpr int kSteps = 40;
  plvpor(vp.x0, vp.x1, vp.y0, vp.y1);
  plwind(0, 4, 0, 1);
  for (int i = 0; i < kSteps; ++i) {
    const double x0 = 4.0 * i / kSteps, x1 = 4.0 * (i + 1) / kSteps;
    plcol1(0.15 + 0.85 * (0.5 * (x0 + x1)) / 4.0);
    PLFLT x[4] = {x0, x1, x1, x0}, y[4] = {0, 0, 1, 1};
    plfill(4, x, y);
  }
  plcol0(kBlack);
  plbox("bcnt", 1, 0, "bc", 0, 0);
  plmtex("b", 2.8, 0.5, 0.5, "share ÷ uniform (1/36)");
}

void title(const std::string& t) {
  plvpor(0.0, 1.0, 0.0, 1.0);
  plwind(0, 1, 0, 1);
  plcol0(kBlack);
  plschr(0, 1.1 * kCharScale);
  plptex(0.5, 0.965, 1, 0, 0.5, t.c_str());
  plschr(0, kCharScale);
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (finite(x)) {
      s += x * x;
      ++n;
    }
  return n ? std::sqrt(s / n) : kNaN;
}

// The left/right layout shared by every figure: room for the y label on the
// left and the legend on the right.
constexpr double kLeft = 0.075, kRight = 0.72;

struct ModelColumns {
  const char* key;     // stations.csv infix
  const char* label;   // for titles
};
/// "after the joint fit", "before any correction"
std::string afterModel(const ModelColumns& m) {
  return std::string(m.key) == "orig" ? "before any correction" : std::string("after the ") + m.label;
}
const ModelColumns kMisfitModels[] = {
    {"orig", "no correction"},
    {"const", "heading-independent offset"},
    {"grid", "heading-dependent sinusoid (grid search)"},
    {"joint", "heading-dependent sinusoid (joint fit)"},
    {"hard_iron", "hard-iron (physical) model"},
    {"truth", "true correction (simulated)"},
};

// ---- the figures -----------------------------------------------------------

/// The values with those beyond the range r put just inside its edge (so
/// that a value off scale is seen, not dropped), counted in *off (if given).
std::vector<double> atTheEdge(const std::vector<double>& v, const Range& r, int* off) {
  std::vector<double> out = v;
  const double top = r.hi - 0.01 * (r.hi - r.lo), bottom = r.lo + 0.01 * (r.hi - r.lo);
  for (double& x : out) {
    if (!finite(x) || (x <= top && x >= bottom)) continue;
    x = x > top ? top : bottom;
    if (off) ++*off;
  }
  return out;
}

/// LADCP - SADCP u and v of each virtual cast per station, for one model.
void drawMisfit(const RunOutputFolder& run, const ModelColumns& m, const Range& yr) {
  const CsvTable& t = run.stations;
  const StationAxis ax = stationAxis(t);
  struct Cast { const char* name; PLINT colour; const char* glyph; };
  const Cast casts[] = {{"down", kBlue, "▼"}, {"up", kOrange, "▲"}, {"mean", kBlack, "•"}};
  const char* comps[] = {"du", "dv"};
  const char* ylabels[] = {"LADCP − SADCP u (cm/s)", "LADCP − SADCP v (cm/s)"};
  const Viewport vps[] = {{kLeft, kRight, 0.53, 0.90}, {kLeft, kRight, 0.10, 0.47}};
  std::string rms_text;
  int off_scale = 0;  // values beyond the shared range, drawn at its edge
  for (int c = 0; c < 2; ++c) {
    axes(vps[c], ax.lo, ax.hi, yr.lo, yr.hi, c == 1 ? "station" : "", ylabels[c],
         c == 1 ? "bcnst" : "bcst");
    shadeSegments(ax, yr.lo, yr.hi);
    zeroLine(ax.lo, ax.hi);
    for (const Cast& k : casts) {
      const std::vector<double> y =
          t.numbers(std::string(k.name) + "_" + m.key + "_" + comps[c] + "_cm_s");
      if (std::string(k.name) == "mean") drawSegmentLine(ax, atTheEdge(y, yr, nullptr), kGrey, 1.0);
      drawPoints(ax.station, atTheEdge(y, yr, &off_scale), k.colour, k.glyph,
                 std::string(k.name) == "mean" ? 1.0 : 0.8);
      if (std::string(k.name) == "mean")
        rms_text += std::string(c == 0 ? "u " : ", v ") + fmt("%.1f", rms(y));
    }
    plcol0(kBlack);
    plbox("bcst", 0, 0, "bcstv", 0, 0);
  }
  // (the legend after both panels, so that it can count what is off scale)
  std::vector<Key> keys = {
      {"down-cast (first " + fmt("%g", run.summary.down_minutes) + " min)", kBlue, false, "▼"},
      {"up-cast (last " + fmt("%g", run.summary.up_minutes) + " min)", kOrange, false, "▲"},
      {"mean cast (whole cast)", kBlack, true, "•", 1.0}};
  if (off_scale > 0) {
    keys.push_back({std::to_string(off_scale) + " beyond ±" + fmt("%.0f", yr.hi) + " cm/s,", kBlack,
                    false, ""});
    keys.push_back({"drawn at the edge", kBlack, false, ""});
  }
  plvpor(vps[0].x0, vps[0].x1, vps[0].y0, vps[0].y1);  // the legend beside the top panel
  plwind(0, 1, 0, 1);
  legend(keys);
  title("LADCP − SADCP " + afterModel(m) + "   (RMS of the mean cast: " + rms_text +
        " cm/s)");
}

/// The recommended model's (a, b) per station: the first harmonic (deg) of
/// each station's own recommended model (stationRecommendedModel).
bool isConstantModel(CorrectionModel m);

void recommendedAb(const RunOutputFolder& run, std::vector<double>* a, std::vector<double>* b) {
  const CsvTable& t = run.stations;
  a->assign(t.rows.size(), kNaN);
  b->assign(t.rows.size(), kNaN);
  const CorrectionModel cruise_model = recommendedModel(run);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const CorrectionModel m = stationRecommendedModel(run, i, cruise_model);
    // a constant has no first harmonic: drawn at a = b = 0 it read as an
    // estimate of zero (it is in the constant-offset figure)
    if (isConstantModel(m)) continue;
    HeadingModel h;
    if (!stationCorrection(t, i, m, &h)) continue;
    firstHarmonic(h, &(*a)[i], &(*b)[i]);
  }
}

bool isConstantModel(CorrectionModel m) {
  return m == CorrectionModel::kConstant || m == CorrectionModel::kJointConstant;
}

/// The distinct recommended models of the used stations, e.g. "hard_iron"
/// or "deviation_card, sinusoid".
std::set<CorrectionModel> recommendedModels(const RunOutputFolder& run) {
  std::set<CorrectionModel> m;
  const CorrectionModel cruise_model = recommendedModel(run);
  for (std::size_t i = 0; i < run.stations.rows.size(); ++i)
    if (run.stations.text(i, "skipped").empty())
      m.insert(stationRecommendedModel(run, i, cruise_model));
  return m;
}
std::string modelList(const std::set<CorrectionModel>& models) {
  std::string s;
  for (CorrectionModel m : models) {
    // the model choice's short names (best_model), which fit a legend
    const char* name = m == CorrectionModel::kJoint ? "sinusoid" : correctionModelName(m);
    s += (s.empty() ? "" : ", ") + std::string(name);
  }
  return s;
}

/// a and b per station: joint with +-2 sigma, the grid as points, the
/// recommended model's line, the truth when given.
void drawAb(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  const StationAxis ax = stationAxis(t);
  const std::set<CorrectionModel> recs = recommendedModels(run);
  const bool rec_joint = recs == std::set<CorrectionModel>{CorrectionModel::kJoint};
  const bool few = t.rows.size() <= 3;  // lone points drawn larger
  std::vector<double> rec_ab[2];
  recommendedAb(run, &rec_ab[0], &rec_ab[1]);
  const char* comp[] = {"a", "b"};
  const char* ylabels[] = {"a: cosine coefficient (deg)", "b: sine coefficient (deg)"};
  const Viewport vps[] = {{kLeft, kRight, 0.53, 0.90}, {kLeft, kRight, 0.10, 0.47}};
  for (int c = 0; c < 2; ++c) {
    const std::string p = comp[c];
    const std::vector<double> joint = t.numbers("joint_" + p + "_deg");
    const std::vector<double> sd = t.numbers("joint_s" + p + "_deg");
    const std::vector<double> grid = t.numbers("grid_" + p + "_deg");
    const std::vector<double> truth = t.numbers("truth_" + p + "_deg");
    std::vector<double> lo(joint.size()), hi(joint.size());
    for (std::size_t i = 0; i < joint.size(); ++i) {
      lo[i] = joint[i] - 2 * sd[i];
      hi[i] = joint[i] + 2 * sd[i];
    }
    Range r;
    r.add(joint);
    r.add(grid);
    r.add(truth);
    r.add(rec_ab[c]);
    r.add(0.0);  // (no correction: the reference every estimate is read against)
    for (std::size_t i = 0; i < lo.size(); ++i)
      if (finite(sd[i]) && sd[i] < 45) {
        r.add(lo[i]);
        r.add(hi[i]);
      }
    r = r.padded(0.12);
    axes(vps[c], ax.lo, ax.hi, r.lo, r.hi, c == 1 ? "station" : "", ylabels[c],
         c == 1 ? "bcnst" : "bcst");
    shadeSegments(ax, r.lo, r.hi);
    zeroLine(ax.lo, ax.hi);
    {
      const Broken l = broken(ax, lo), h = broken(ax, hi);
      drawBand(l.x, l.y, h.y, kBand);
    }
    drawLoneErrorBars(ax, joint, sd, kSky);
    drawSegmentLine(ax, joint, kBlue, 2.0);
    drawPoints(ax.station, grid, kOrange, "•", few ? 2.5 : 1.2);
    if (!rec_joint) drawSegmentLine(ax, rec_ab[c], kGreen, 2.5);
    if (run.has_truth()) drawSegmentLine(ax, truth, kVermillion, 2.0, 2);
    plcol0(kBlack);
    plbox("bcst", 0, 0, "bcstv", 0, 0);
    if (c == 0) {
      // only what has data; a fit that gave no station a value says so
      std::vector<Key> keys;
      if (anyFinite(joint)) {
        keys.push_back({rec_joint ? "joint fit (recommended)" : "joint fit", kBlue, true, ""});
        keys.push_back({"joint ±2σ", kBand, false, "■"});
      } else {
        keys.push_back({"joint fit: none (see joint_note)", kBlue, false, ""});
      }
      if (anyFinite(grid)) keys.push_back({"grid search (running mean)", kOrange, false, "•"});
      if (!rec_joint && anyFinite(rec_ab[0]))
        // (several models, one per segment, are too long for the key; the
        // report's caption names them)
        keys.push_back({recs.size() == 1 ? "recommended: " + modelList(recs)
                                         : std::string("recommended (per segment)"),
                        kGreen, true, "", 2.5});
      if (std::any_of(recs.begin(), recs.end(), isConstantModel))
        keys.push_back({anyFinite(rec_ab[0]) ? "(constant: no a, b)"
                                             : "recommended: constant",
                        kGreen, false, ""});
      if (run.has_truth()) keys.push_back({"truth (simulated)", kVermillion, true, "", 2.0, 2});
      legend(keys);
    }
  }
  title("Heading-dependent correction C = a cos θ + b sin θ per station");
}

/// The recommended correction's mean and second harmonic per station (the
/// deviation cards' terms beyond the sinusoid), each with ±2σ.
void drawRecommendedTerms(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  const StationAxis ax = stationAxis(t);
  struct Term { const char* col; const char* sd; const char* truth; const char* label; PLINT colour; };
  const Term terms[] = {
      {"best_const_deg", "best_const_sd_deg", "truth_c0_deg", "mean c0 (deg)", kBlue},
      {"best_a2_deg", "best_a2_sd_deg", "truth_a2_deg", "a2: cos 2θ (deg)", kGreen},
      {"best_b2_deg", "best_b2_sd_deg", "truth_b2_deg", "b2: sin 2θ (deg)", kPurple}};
  const Viewport vps[] = {{kLeft, kRight, 0.64, 0.90}, {kLeft, kRight, 0.37, 0.61},
                          {kLeft, kRight, 0.10, 0.34}};
  for (int k = 0; k < 3; ++k) {
    const std::vector<double> y = t.numbers(terms[k].col), sd = t.numbers(terms[k].sd);
    const std::vector<double> truth = t.numbers(terms[k].truth);
    std::vector<double> lo(y.size()), hi(y.size());
    Range r;
    r.add(y);
    r.add(truth);
    for (std::size_t i = 0; i < y.size(); ++i) {
      lo[i] = y[i] - 2 * sd[i];
      hi[i] = y[i] + 2 * sd[i];
      if (finite(sd[i]) && sd[i] < 20) {
        r.add(lo[i]);
        r.add(hi[i]);
      }
    }
    r.add(0.0);
    r = r.padded(0.12);
    axes(vps[k], ax.lo, ax.hi, r.lo, r.hi, k == 2 ? "station" : "", terms[k].label,
         k == 2 ? "bcnst" : "bcst");
    // the segments named once, above the top panel (inside each panel the
    // names ran into the ticks of the panel's top edge)
    shadeSegments(ax, r.lo, r.hi, false);
    if (k == 0) nameSegmentsAbove(ax);
    zeroLine(ax.lo, ax.hi);
    const Broken l = broken(ax, lo), h = broken(ax, hi);
    drawBand(l.x, l.y, h.y, kBand);
    drawLoneErrorBars(ax, y, sd, kSky);
    drawSegmentLine(ax, y, terms[k].colour, 2.0);
    drawPoints(ax.station, y, terms[k].colour, "•", 0.8);
    if (run.has_truth()) drawSegmentLine(ax, truth, kVermillion, 2.0, 2);
    plcol0(kBlack);
    plbox("bcst", 0, 0, "bcstv", 0, 0);
    std::vector<Key> keys = {{"recommended model", terms[k].colour, true, "•"},
                             {"±2σ", kBand, false, "■"}};
    if (run.has_truth() && anyFinite(truth))
      keys.push_back({"truth (simulated)", kVermillion, true, "", 2.0, 2});
    legend(keys);
  }
  // (the panels' axis titles say which term is which: the whole formula
  // in the title ran past the figure's edge)
  title("Recommended model's mean c0 and second harmonic (" +
        modelList(recommendedModels(run)) + ")");
}

/// The heading-independent offset per station, with its sigma.
void drawConstant(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  const StationAxis ax = stationAxis(t);
  const std::vector<double> c = t.numbers("const_deg");
  const std::vector<double> jc = t.numbers("joint_const_deg");
  const std::vector<double> js = t.numbers("joint_const_sd_deg");
  Range r;
  r.add(c);
  r.add(jc);
  for (std::size_t i = 0; i < jc.size(); ++i)
    if (finite(js[i]) && js[i] < 45) {
      r.add(jc[i] - js[i]);
      r.add(jc[i] + js[i]);
    }
  r = r.padded(0.12);
  axes({kLeft, kRight, 0.12, 0.88}, ax.lo, ax.hi, r.lo, r.hi, "station",
       "heading-independent offset c (deg)");
  shadeSegments(ax, r.lo, r.hi);
  zeroLine(ax.lo, ax.hi);
  drawErrorBars(ax.station, jc, js, kSky);
  drawSegmentLine(ax, jc, kBlue, 1.5);
  drawPoints(ax.station, jc, kBlue, "•", 0.9);
  drawPoints(ax.station, c, kOrange, "◆", 0.7);
  plcol0(kBlack);
  plbox("bcst", 0, 0, "bcstv", 0, 0);
  legend({{"joint fit ±1σ", kBlue, true, "•", 1.5},
          {"per station (closed form)", kOrange, false, "◆"}});
  title("Heading-independent offset per station (velocities turned clockwise by c)");
}

/// Correction amplitude against the horizontal field H, with the physical
/// model's prediction per segment.
void drawAmplitudeVsH(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  const std::vector<double> H = t.numbers("H_nT");
  std::vector<double> Hk(H.size());
  for (std::size_t i = 0; i < H.size(); ++i) Hk[i] = H[i] / 1000.0;  // µT
  const std::vector<double> amp = t.numbers("joint_amp_deg");
  const std::vector<double> amp_sd = t.numbers("joint_amp_sd_deg");
  std::vector<double> hi_amp(t.rows.size(), kNaN), truth_amp(t.rows.size(), kNaN);
  // the recommended model's, when it is neither of the two drawn anyway
  std::vector<double> rec_amp(t.rows.size(), kNaN);
  const std::set<CorrectionModel> recs = recommendedModels(run);
  const bool rec_own = std::any_of(recs.begin(), recs.end(), [](CorrectionModel m) {
    return m != CorrectionModel::kJoint && m != CorrectionModel::kHardIron;
  });
  auto amplitude = [&](std::size_t i, CorrectionModel m, double* out) {
    HeadingModel h;
    if (!stationCorrection(t, i, m, &h)) return;
    double a = 0, b = 0, ph = 0;
    firstHarmonic(h, &a, &b);
    amplitudePhase(a, b, out, &ph);
  };
  const CorrectionModel cruise_model = recommendedModel(run);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    amplitude(i, CorrectionModel::kHardIron, &hi_amp[i]);
    if (rec_own) amplitude(i, stationRecommendedModel(run, i, cruise_model), &rec_amp[i]);
    double ph = 0;
    if (run.has_truth())
      amplitudePhase(t.number(i, "truth_a_deg"), t.number(i, "truth_b_deg"), &truth_amp[i], &ph);
  }
  Range x, y;
  x.add(Hk);
  const bool one_H = x.ok() && x.hi - x.lo < 1e-6;
  y.add(amp);
  y.add(hi_amp);
  y.add(truth_amp);
  y.add(rec_amp);
  for (std::size_t i = 0; i < amp.size(); ++i)
    if (finite(amp_sd[i]) && amp_sd[i] < 30) y.add(amp[i] + 2 * amp_sd[i]);
  x = x.padded(0.08);
  y.lo = 0;
  y = y.padded(0.05);
  y.lo = 0;
  axes({kLeft, kRight, 0.12, 0.88}, x.lo, x.hi, y.lo, y.hi,
       "Earth's horizontal field H (µT)", "amplitude of the correction (deg)");
  std::vector<double> two_sd(amp_sd.size());
  for (std::size_t i = 0; i < amp_sd.size(); ++i) two_sd[i] = 2 * amp_sd[i];
  drawErrorBars(Hk, amp, two_sd, kSky);
  drawPoints(Hk, amp, kBlue, "•", 0.9);
  drawPoints(Hk, hi_amp, kGreen, "◆", 0.7);
  if (rec_own) drawPoints(Hk, rec_amp, kGrey, "▲", 0.7);
  if (run.has_truth()) drawPoints(Hk, truth_amp, kVermillion, "×", 0.9);
  std::vector<Key> keys = {{"joint fit ±2σ", kBlue, false, "•"},
                           {"hard-iron walk, per station", kGreen, false, "◆"}};
  if (rec_own) keys.push_back({"recommended model", kGrey, false, "▲"});
  if (run.has_truth()) keys.push_back({"truth (simulated)", kVermillion, false, "×"});
  // the physical model: one field |b| for the whole segment gives
  // amplitude(H) (the per-segment fit, not the walk the points show)
  const PLINT seg_colours[] = {kBlack, kPurple, kOrange, kGrey, kSky};
  int g = 0;
  for (const auto& s : run.summary.hard_iron_segments) {
    const double bmag = std::hypot(s.bf_nT, s.br_nT);
    if (!finite(bmag) || bmag <= 0) continue;
    std::vector<double> hx, hy;
    for (int k = 0; k <= 200; ++k) {
      const double h_nT = 1000.0 * (x.lo + (x.hi - x.lo) * k / 200.0);
      double a = NAN, b = NAN, am = NAN, ph = 0;
      if (h_nT > bmag * 1.0001) {
        firstHarmonic(HeadingModel::hardIron(bmag, 0, h_nT), &a, &b);
        amplitudePhase(a, b, &am, &ph);
      }
      hx.push_back(h_nT / 1000.0);
      hy.push_back(am <= y.hi ? am : NAN);
    }
    const PLINT col = seg_colours[g % 5];
    drawLine(hx, hy, col, 2.0, 3);
    // (a field whose solve did not converge is where it stopped: said)
    const bool stopped = s.note.rfind("not converged", 0) == 0;
    if (g == 0) keys.push_back({"dashed: one field per segment", kBlack, false, ""});
    keys.push_back({s.segment + ": |b| = " + fmt("%.0f", bmag) + " nT", col, true, "", 2.0, 3});
    if (stopped) keys.push_back({"(where its solve stopped)", col, false, ""});
    ++g;
  }
  plcol0(kBlack);
  plbox("bcst", 0, 0, "bcstv", 0, 0);
  legend(keys);
  title(one_H ? "Correction amplitude against H (" + fmt("%.1f", x.lo + 0.5 * (x.hi - x.lo)) +
                    " µT at every station here: no dependence on H to see)"
              : std::string("Correction amplitude against H: a hard-iron field b gives asin(|b|/H)"));
}

/// Half the width of one station's bar on the axis: 0.45 of the axis's
/// unit, and at least a thousandth of the axis, so that a station far from
/// the rest does not make the others' bars vanish.
double stationBarHalfWidth(const StationAxis& ax) {
  return std::max(0.45 * ax.unit, 1e-3 * (ax.hi - ax.lo));
}

/// Headings the package sampled per station, its net turns and the flow
/// past it.
void drawHeadings(const RunOutputFolder& run) {
  const CsvTable& t = run.stations;
  const StationAxis ax = stationAxis(t);
  // histogram image: station x heading bin, shade = fraction of ensembles
  const Viewport top{kLeft, kRight, 0.50, 0.90};
  axes(top, ax.lo, ax.hi, 0, 360, "", "measured heading (deg)", "bcst", "bcnstv");
  nameSegmentsAbove(ax);
  plscmap1n(64);
  {
    PLFLT pos[2] = {0, 1}, r[2] = {0.92, 0.0}, gr[2] = {0.95, 0.30}, b[2] = {1.0, 0.55};
    plscmap1l(1, 2, pos, r, gr, b, nullptr);
  }
  if (run.has_headings) {
    const CsvTable& h = run.headings;
    const double half = stationBarHalfWidth(ax);
    std::map<int, int> total;
    for (std::size_t i = 0; i < h.rows.size(); ++i)
      total[static_cast<int>(h.number(i, "station"))] += static_cast<int>(h.number(i, "ensembles"));
    for (std::size_t i = 0; i < h.rows.size(); ++i) {
      const int st = static_cast<int>(h.number(i, "station"));
      const double n = h.number(i, "ensembles");
      if (!(n > 0) || total[st] <= 0) continue;
      const double f = std::min(1.0, (n / total[st]) / (4.0 / 36.0));  // 4x uniform = full
      const double b0 = h.number(i, "heading_bin_deg");
      plcol1(0.15 + 0.85 * f);
      PLFLT x[4] = {st - half, st + half, st + half, st - half};
      PLFLT y[4] = {b0, b0, b0 + 10, b0 + 10};
      plfill(4, x, y);
    }
  }
  segmentBoundaries(ax, 0, 360);
  plcol0(kBlack);
  plbox("bcst", 0, 0, "bcstv", 90, 3);  // (headings every 90 deg; stations as axes() ticks them)
  legend({{"shade: share of the cast's", kBlack, false, ""},
          {"ensembles in each 10° bin", kBlack, false, ""},
          {"(white: none)", kBlack, false, ""}});
  shadeScale({0.775, 0.965, 0.575, 0.605});
  // net turns
  const std::vector<double> turns = t.numbers("package_turns");
  Range r;
  r.add(turns);
  r.add(2);
  r.add(-2);
  r = r.padded(0.1);
  axes({kLeft, kRight, 0.30, 0.46}, ax.lo, ax.hi, r.lo, r.hi, "", "net turns", "bcst", "bcnstv");
  shadeSegments(ax, r.lo, r.hi, false);
  zeroLine(ax.lo, ax.hi);
  plcol0(kGrey);
  pllsty(3);
  pljoin(ax.lo, 1.5, ax.hi, 1.5);
  pljoin(ax.lo, -1.5, ax.hi, -1.5);
  pllsty(1);
  drawPoints(ax.station, turns, kPurple, "•", 0.9);
  legend({{"net turns of the heading", kPurple, false, "•"},
          {"±1.5 turns: spinning", kGrey, true, "", 1.0, 3}});
  // flow past the package
  std::vector<double> flow = t.numbers("flow_past_package_ms");
  for (double& f : flow) f *= 100.0;
  Range q;
  q.add(flow);
  q.add(0);
  q = q.padded(0.1);
  q.lo = 0;
  axes({kLeft, kRight, 0.08, 0.26}, ax.lo, ax.hi, q.lo, q.hi, "station", "flow (cm/s)");
  shadeSegments(ax, q.lo, q.hi, false);
  drawSegmentLine(ax, flow, kGreen, 1.5);
  drawPoints(ax.station, flow, kGreen, "•", 0.7);
  legend({{"flow past the package", kGreen, true, "•", 1.5}});
  title("Headings sampled (spinning or kiting) and the flow past the package");
}

/// Each compass segment's colour, by its index.
const PLINT kSegmentColours[] = {kBlue, kVermillion, kGreen, kPurple, kOrange, kSky};
PLINT segmentColour(std::size_t g) { return kSegmentColours[g % 6]; }

/// The curves of one fit's step evidence worth drawing: more than one
/// candidate, and evidence that depends on the step (a segment of one
/// station has no step to choose: its evidence is flat).
bool hasCurve(const RunSummary::StepEvidence& e) { return stepIdentified(e); }

/// Segment names in first-seen order (colour index).
std::vector<std::string> segmentNames(const RunSummary& s) {
  std::vector<std::string> names;
  auto add = [&](const std::string& g) {
    if (std::find(names.begin(), names.end(), g) == names.end()) names.push_back(g);
  };
  for (const auto& e : s.step_evidence)
    if (hasCurve(e)) add(e.segment);
  for (const auto& c : s.model_choice) add(c.segment);
  return names;
}

std::size_t indexOf(const std::vector<std::string>& v, const std::string& x) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), x) - v.begin());
}

/// The legend's lines of one segment's curve: c + A1 cos(θ − φ1), then
/// + A2 cos(2θ − φ2) where fitted.
std::vector<std::string> curveFormula(const ComparisonCurve& c) {
  std::vector<std::string> lines{fmt("%.1f", c.constant_deg) + "°"};
  double amp = 0, ph = 0;
  if (c.harmonics >= 1) {
    amplitudePhase(c.a1_deg, c.b1_deg, &amp, &ph);
    lines[0] += " + " + fmt("%.1f", amp) + "° cos(θ − " + fmt("%.0f", ph) + "°)";
  }
  if (c.harmonics >= 2) {
    amplitudePhase(c.a2_deg, c.b2_deg, &amp, &ph);
    lines.push_back("  + " + fmt("%.1f", amp) + "° cos(2θ − " + fmt("%.0f", ph) + "°)");
  }
  return lines;
}

/// Up - down heading against the down heading, each segment's bins and its
/// curve (compass_comparison_curve.h) in the segment's colour.
void drawCompassComparison(const RunOutputFolder& run) {
  const std::vector<ComparisonCurve> curves = compassComparisonCurves(run.comparison, run.stations);
  Range yr;
  for (const ComparisonCurve& c : curves) yr.add(c.up_minus_down_deg);
  yr = yr.padded(0.1);
  axes({kLeft, kRight, 0.12, 0.88}, 0, 360, yr.lo, yr.hi, "down-head heading (deg)",
       "up − down heading (deg)", "bcnst", "bcnstv");
  plcol0(kBlack);
  plbox("", 45, 3, "", 0, 0);
  // each segment in the colour the other figures give it (its place among
  // the summary's segments; after them, in the comparison's order)
  std::vector<std::string> names = segmentNames(run.summary);
  std::vector<Key> keys;
  for (std::size_t g = 0; g < curves.size(); ++g) {
    const ComparisonCurve& c = curves[g];
    if (indexOf(names, c.segment) == names.size()) names.push_back(c.segment);
    const PLINT col = segmentColour(indexOf(names, c.segment));
    drawPoints(c.heading_deg, c.up_minus_down_deg, col, "•", 0.8);
    std::vector<double> cx, cy;
    for (int k = 0; k <= 360; k += 2) {
      cx.push_back(k);
      cy.push_back(c.at(k));
    }
    drawLine(cx, cy, col, 2.5);
    keys.push_back({c.segment.empty() ? "fitted" : c.segment, col, true, "•", 2.5});
    for (const std::string& line : curveFormula(c)) keys.push_back({line, kBlack, false, ""});
  }
  keys.push_back({"(points: one station's 10° bin)", kBlack, false, ""});
  legend(keys);
  title("Dual-head compass comparison: up − down heading against heading");
}

// ---- the walks' steps by their evidence and the model choice ---------------

/// One panel: -2 log evidence above its minimum against the step (log x),
/// one curve per segment and fit, the chosen step marked.
/// Δ(−2 log evidence) beyond which the curves run off the top: the region
/// that decides (a difference of 2 is a factor e in probability) stays readable.
constexpr double kEvidenceCap = 40;

void drawEvidencePanel(const std::vector<std::string>& segs,
                       const std::vector<const RunSummary::StepEvidence*>& curves,
                       const Viewport& vp, const std::string& xlabel, bool ylabel,
                       const std::string& panel_title) {
  Range xr, yr;
  yr.add(0.0);
  double top = 0;
  for (const auto* e : curves) {
    double lo = INFINITY;
    for (double v : e->m2_log_evidence)
      if (finite(v)) lo = std::min(lo, v);
    for (std::size_t i = 0; i < e->step.size(); ++i) {
      if (e->step[i] > 0) xr.add(std::log10(e->step[i]));
      if (finite(e->m2_log_evidence[i])) top = std::max(top, e->m2_log_evidence[i] - lo);
    }
  }
  yr.add(std::min(std::max(top, 4.0), kEvidenceCap));
  xr = xr.padded(0.05);
  yr = yr.padded(0.04);
  yr.lo = -0.04 * yr.hi;  // the chosen steps' marks at 0 stay visible
  axes(vp, xr.lo, xr.hi, yr.lo, yr.hi, xlabel.c_str(), ylabel ? "Δ(−2 log evidence)" : "",
       "bclnst", "bcnstv");
  plmtex("t", 0.8, 0.5, 0.5, panel_title.c_str());
  for (const auto* e : curves) {
    double lo = INFINITY;
    for (double v : e->m2_log_evidence)
      if (finite(v)) lo = std::min(lo, v);
    std::vector<double> x, y;
    double cx = kNaN, cy = kNaN;
    for (std::size_t i = 0; i < e->step.size(); ++i) {
      x.push_back(e->step[i] > 0 ? std::log10(e->step[i]) : kNaN);
      y.push_back(e->m2_log_evidence[i] - lo);
      if (e->step[i] == e->chosen) {
        cx = x.back();
        cy = y.back();
      }
    }
    const PLINT col = segmentColour(indexOf(segs, e->segment));
    drawLine(x, y, col, 2.0, e->fit == "constant" ? 2 : 1);
    drawPoints(x, y, col, "•", 0.7);
    if (finite(cx) && finite(cy)) drawPoints({cx}, {cy}, col, "◆", 1.6);
  }
  plcol0(kBlack);
  plbox("bcst", 0, 0, "bcstv", 0, 0);
}

/// sign(x) log10(1 + |x|): differences from 0.1 to thousands on one axis.
double symLog(double x) { return (x < 0 ? -1 : 1) * std::log10(1 + std::fabs(x)); }

/// The model choice: each model's held-out score above the segment's best,
/// with its standard error, the recommended model marked.
void drawModelChoicePanel(const RunSummary& s, const std::vector<std::string>& segs,
                          const Viewport& vp) {
  std::vector<std::string> models;
  for (const auto& c : s.model_choice)
    for (const auto& m : c.scores)
      if (finite(m.cv) && std::find(models.begin(), models.end(), m.model) == models.end())
        models.push_back(m.model);
  Range yr;
  yr.add(0.0);
  yr.add(symLog(1.0));
  for (const auto& c : s.model_choice)
    for (const auto& m : c.scores)
      if (finite(m.delta)) yr.add(symLog(m.delta + (finite(m.delta_se) ? m.delta_se : 0)));
  yr = yr.padded(0.08);
  yr.lo = std::min(yr.lo, -0.08);
  const double xlo = -0.6, xhi = models.size() - 0.4;
  axes(vp, xlo, xhi, yr.lo, yr.hi, "", "", "bc", "bc");
  plmtex("l", 4.6, 0.5, 0.5, "score − segment's lowest (σ²)");  // clear of the tick labels
  // y ticks at 0, 1, 3, 10, 30, ... (labels outside the window: plmtex)
  for (double v : {0.0, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 1e4, 3e4, 1e5}) {
    const double y = symLog(v);
    if (y > yr.hi) break;
    plcol0(kGrey);
    pllsty(v == 0 ? 1 : 3);
    pljoin(xlo, y, xhi, y);
    pllsty(1);
    plcol0(kBlack);
    const std::string label = v >= 1000 ? fmt("%gk", v / 1000) : fmt("%g", v);  // short: clear of the axis label
    plmtex("lv", 0.6, (y - yr.lo) / (yr.hi - yr.lo), 1.0, label.c_str());
  }
  // model names under the axis
  for (std::size_t k = 0; k < models.size(); ++k)
    plmtex("b", 1.6, (k - xlo) / (xhi - xlo), 0.5, models[k].c_str());
  plmtex("b", 3.2, 0.5, 0.5, "model (cross-validated over stations)");
  const double n = std::max<std::size_t>(1, s.model_choice.size());
  for (std::size_t g = 0; g < s.model_choice.size(); ++g) {
    const auto& c = s.model_choice[g];
    const PLINT col = segmentColour(indexOf(segs, c.segment));
    const double dx = n > 1 ? 0.5 * (g / (n - 1) - 0.5) : 0.0;
    for (const auto& m : c.scores) {
      if (!finite(m.delta)) continue;
      const double x = indexOf(models, m.model) + dx;
      if (finite(m.delta_se) && m.delta_se > 0) {
        plcol0(col);
        pljoin(x, symLog(std::max(0.0, m.delta - m.delta_se)), x, symLog(m.delta + m.delta_se));
      }
      const bool rec = m.model == c.recommended;
      drawPoints({x}, {symLog(m.delta)}, col, rec ? "★" : "•", rec ? 1.8 : 1.1);
    }
  }
  plcol0(kBlack);
  plbox("bc", 0, 0, "bc", 0, 0);
}

/// "deg per sqrt(day)" -> "deg per √day"
std::string displayUnit(std::string u) {
  const std::string k = "sqrt(day)";
  const auto p = u.find(k);
  if (p != std::string::npos) u.replace(p, k.size(), "√day");
  return u;
}

/// The random walks' steps by their evidence per segment, and the
/// cross-validated model choice (docs/design.md §4.3, §12).
void drawModelChoice(const RunOutputFolder& run) {
  const RunSummary& s = run.summary;
  const std::vector<std::string> segs = segmentNames(s);
  std::vector<const RunSummary::StepEvidence*> deg, nT;
  for (const auto& e : s.step_evidence)
    if (hasCurve(e)) (e.fit == "hard_iron" ? nT : deg).push_back(&e);
  const bool top = !deg.empty() || !nT.empty(), bottom = !s.model_choice.empty();
  const double split = top && bottom ? 0.52 : 0.10;
  if (top) {
    const Viewport all{kLeft, kRight, split + 0.06, 0.90};
    const bool both = !deg.empty() && !nT.empty();
    const double mid = 0.5 * (kLeft + kRight);
    if (!deg.empty())
      drawEvidencePanel(segs, deg, both ? Viewport{kLeft, mid - 0.03, all.y0, all.y1} : all,
                        "step (" + displayUnit(deg[0]->unit) + ")", true,
                        "walk of the sinusoid (and the constant)");
    if (!nT.empty())
      drawEvidencePanel(segs, nT, both ? Viewport{mid + 0.04, kRight, all.y0, all.y1} : all,
                        "step (" + displayUnit(nT[0]->unit) + ")", !both,
                        "walk of the hard-iron field");
    std::vector<Key> keys;
    for (std::size_t g = 0; g < segs.size(); ++g)
      keys.push_back({"segment " + segs[g], segmentColour(g), true, ""});
    if (!deg.empty()) {
      keys.push_back({"sinusoid (a, b)", kBlack, true, "", 2.0, 1});
      if (std::any_of(deg.begin(), deg.end(), [](const auto* e) { return e->fit == "constant"; }))
        keys.push_back({"constant c", kBlack, true, "", 2.0, 2});
    }
    keys.push_back({"step used (most probable)", kBlack, false, "◆"});
    legend(keys);
  }
  if (bottom) {
    drawModelChoicePanel(s, segs, {kLeft, kRight, 0.12, top ? split - 0.06 : 0.88});
    std::vector<Key> keys;
    for (std::size_t g = 0; g < s.model_choice.size(); ++g)
      keys.push_back({"segment " + s.model_choice[g].segment,
                      segmentColour(indexOf(segs, s.model_choice[g].segment)), true, "•"});
    keys.push_back({"recommended", kBlack, false, "★"});
    keys.push_back({"bar: ±1 standard error", kBlack, false, ""});
    const bool set_aside = std::any_of(s.model_choice.begin(), s.model_choice.end(),
                                       [](const auto& c) { return !c.set_aside.empty(); });
    keys.push_back({set_aside ? "★: simplest within 1 s.e., or the" : "★: simplest within 1 s.e.",
                    kBlack, false, ""});
    if (set_aside) keys.push_back({"rule among the rest (note)", kBlack, false, ""});
    // a segment whose recommended model has no score (nothing could be
    // compared there: a prior choice, said in the note) has no star to draw
    bool header = false;
    for (const auto& c : s.model_choice) {
      const bool scored = std::any_of(c.scores.begin(), c.scores.end(), [&c](const auto& m) {
        return m.model == c.recommended && std::isfinite(m.delta);
      });
      if (scored || c.recommended.empty()) continue;
      if (!header) keys.push_back({"recommended, not compared:", kBlack, false, ""});
      header = true;
      keys.push_back({c.segment + ": " + c.recommended, segmentColour(indexOf(segs, c.segment)),
                      true, ""});
    }
    legend(keys);
  }
  std::string t = "Random-walk steps by their evidence";
  if (bottom)
    t = top ? t + ", and the model choice (" + std::to_string(s.model_choice_folds) +
                  "-fold cross-validation)"
            : "Model choice (" + std::to_string(s.model_choice_folds) + "-fold cross-validation)";
  title(t);
}

/// Whether the run computed anything drawModelChoice shows.
bool hasModelChoiceFigure(const RunSummary& s) {
  return !s.model_choice.empty() ||
         std::any_of(s.step_evidence.begin(), s.step_evidence.end(), hasCurve);
}

/// Every figure name this file can write, and the one earlier versions
/// wrote (gcv).
const char* const kFigureNames[] = {
    "misfit_orig", "misfit_const", "misfit_grid", "misfit_joint", "misfit_hard_iron",
    "misfit_recommended", "misfit_truth", "heading_dependent_ab", "recommended_terms",
    "constant_offset", "amplitude_vs_H", "headings_and_flow", "compass_comparison",
    "model_choice", "gcv"};

/// A figure of ours that this drawing did not write is an older run's (e.g.
/// `compasscal report` on a folder whose data no longer support it): removed,
/// so that figures/ never shows what the report does not.
void removeStaleFigures(const std::string& dir, const std::vector<FigureFile>& written) {
  for (const char* name : kFigureNames) {
    if (std::any_of(written.begin(), written.end(),
                    [&](const FigureFile& f) { return f.name == name; }))
      continue;
    for (const char* ext : {".png", ".svg"}) std::remove((dir + "/" + name + ext).c_str());
  }
}

/// What the model choice's held-out stations were scored on, for a caption.
std::string scoredOn(const RunSummary& s) {
  return s.model_choice_scored_on == "oscillation"
             ? "the heading-oscillation evidence, no station having SADCP"
             : "the virtual casts";
}

/// One y range for every model's misfits, so that before and after compare
/// by eye: the 99th percentile of every model, or the uncorrected maximum
/// when larger (up to 3 times that), cm/s.
Range misfitRange(const CsvTable& t) {
  std::vector<double> all;
  for (const ModelColumns& m : kMisfitModels)
    for (const char* cast : {"down", "up", "mean"})
      for (const char* comp : {"du", "dv"}) {
        const auto v = t.numbers(std::string(cast) + "_" + m.key + "_" + comp + "_cm_s");
        all.insert(all.end(), v.begin(), v.end());
      }
  const Range yr = symmetricRange(all);
  double orig = 0;
  for (const char* cast : {"down", "up", "mean"})
    for (const char* comp : {"du", "dv"})
      for (double v : t.numbers(std::string(cast) + "_orig_" + comp + "_cm_s"))
        if (finite(v)) orig = std::max(orig, 1.05 * std::fabs(v));
  const double m = std::min(std::max(yr.hi, orig), 3 * yr.hi);
  return Range{-m, m};
}

}  // namespace

std::vector<FigureFile> writeFigures(const RunOutputFolder& run, const FigureOptions& opt) {
  return writeFiguresAlongside(run, opt, nullptr);
}

std::vector<FigureFile> writeFiguresAlongside(const RunOutputFolder& run, const FigureOptions& opt,
                                              const std::function<void()>& alongside) {
  if (opt.width_px < 400 || opt.height_px < 300)
    throw std::invalid_argument("figure size must be at least 400 x 300 pixels");
  if (opt.processes < 1 || opt.processes > 16)
    throw std::invalid_argument("figure processes must be 1..16");
  // PLplot keeps its streams in global state: one figure set at a time
  static std::mutex plplot;
  std::lock_guard<std::mutex> lock(plplot);
  const std::string dir = run.folder + "/figures";
  makeFolders(dir);
  // the figures are listed first, then drawn (on several processes)
  std::vector<FigureFile> out;
  std::vector<std::function<void()>> draws;
  auto emit = [&](const std::string& name, const std::string& title_text,
                  const std::string& caption, const std::function<void()>& draw) {
    FigureFile f;
    f.name = name;
    f.title = title_text;
    f.caption = caption;
    f.width_px = opt.width_px;
    f.height_px = opt.height_px;
    f.png = "figures/" + name + ".png";
    if (opt.svg) f.svg = "figures/" + name + ".svg";
    out.push_back(f);
    draws.push_back(draw);
  };
  const CsvTable& t = run.stations;
  const Range yr = misfitRange(t);
  // the recommended model's misfits get a figure of their own when some
  // station's model has none (the model choice's constant or a card)
  const std::set<CorrectionModel> recs = recommendedModels(run);
  const std::string rec_label = "recommended model (" + modelList(recs) + ")";
  std::vector<ModelColumns> misfit_models(std::begin(kMisfitModels), std::end(kMisfitModels));
  if (std::any_of(recs.begin(), recs.end(), [](CorrectionModel m) {
        return m != CorrectionModel::kJoint && m != CorrectionModel::kHardIron &&
               m != CorrectionModel::kGrid && m != CorrectionModel::kConstant;
      }))
    misfit_models.insert(misfit_models.end() - 1, ModelColumns{"recommended", rec_label.c_str()});
  for (const ModelColumns& m : misfit_models) {
    if (!anyFinite(t.numbers(std::string("mean_") + m.key + "_du_cm_s"))) continue;
    emit(std::string("misfit_") + m.key, "LADCP − SADCP " + afterModel(m),
         "LADCP minus SADCP velocity (cm/s; u east, v north) of the three virtual casts per "
         "station " + afterModel(m) +
             "; compass segments shaded.  Same axes for every model.",
         [&run, &yr, m] { drawMisfit(run, m, yr); });
  }
  if (anyFinite(t.numbers("joint_a_deg")) || anyFinite(t.numbers("grid_a_deg")))
    emit("heading_dependent_ab", "Heading-dependent correction per station",
         "C = a cos θ + b sin θ (deg) per station: the joint fit with its ±2σ band, the grid "
         "search (after the running mean) as points, the recommended model's first harmonic" +
             std::string(run.has_truth() ? ", and the simulated truth." : "."),
         [&] { drawAb(run); });
  {  // the card's terms, when the recommended correction has them
    bool beyond = false;
    for (const char* col : {"best_const_deg", "best_a2_deg", "best_b2_deg"})
      for (double v : t.numbers(col)) beyond |= finite(v) && v != 0;
    if (beyond)
      emit("recommended_terms", "Recommended correction beyond the sinusoid",
           "The mean c0 and the second harmonic (a2, b2) of the recommended model's correction "
           "C(θ) per station (deg; harmonics over uniformly sampled headings, σ propagated from "
           "the fit's covariance) with ±2σ bands; the first harmonic is in the heading-dependent "
           "figure.  Models: " + modelList(recs) + ".",
           [&] { drawRecommendedTerms(run); });
  }
  if (anyFinite(t.numbers("const_deg")))
    emit("constant_offset", "Heading-independent offset per station",
         "The constant offset c (deg) per station: the closed form of each station alone and "
         "the joint fit with ±1σ.",
         [&] { drawConstant(run); });
  if (anyFinite(t.numbers("H_nT")) && anyFinite(t.numbers("joint_amp_deg")))
    emit("amplitude_vs_H", "Correction amplitude against the horizontal field",
         "Amplitude of the heading-dependent correction (deg) against Earth's horizontal field "
         "H (µT) from IGRF: the joint fit per station (±2σ), the hard-iron walk per station, the "
         "recommended model's first harmonic when it is another (" + modelList(recs) + "), and "
         "(dashed) the amplitude asin(|b|/H) that one field |b| for the whole segment gives (the "
         "per-segment hard-iron fit, a cross-check: where the field walks, the points leave it).",
         [&] { drawAmplitudeVsH(run); });
  emit("headings_and_flow", "Headings sampled and the flow past the package",
       "Per station: the share of the cast's ensembles in each 10° bin of measured heading "
       "(spinning packages fill the column, kiting ones a band), the net turns of the heading, "
       "and the mean flow past the package (cm/s).",
       [&] { drawHeadings(run); });
  if (run.has_comparison)
    emit("compass_comparison", "Dual-head compass comparison",
         "Up-head minus down-head heading (deg) in 10° bins of the down head's heading, every "
         "station, and each compass segment's fitted constant + first harmonic + second harmonic "
         "(the second where its bins fill at least 18 of the 36 sectors of 10°, the first where 9).",
         [&] { drawCompassComparison(run); });
  if (hasModelChoiceFigure(run.summary))
    emit("model_choice", "Random-walk steps and the model choice",
         "Top: for each fit with a random walk, −2 log of its evidence (marginal likelihood) "
         "against the walk's step, above its minimum (clipped at 40), per compass segment (log "
         "step axis); the "
         "step used, the most probable, marked ◆; the σ of every station are marginalised over "
         "the steps by these weights.  Bottom: each model's K-fold cross-validated score (the "
         "summed held-out Huber misfit of " + scoredOn(run.summary) + ", in units of σ²) above the "
         "segment's lowest, with ±1 standard error of that difference over the stations "
         "(axis in sign·log10(1 + x)); the recommended model ★.",
         [&] { drawModelChoice(run); });
  // job 0 the other output (in this process), job k the figure k - 1
  runSplitAcrossProcesses(out.size() + 1, opt.processes, [&](std::size_t job) {
    if (job == 0) {
      if (alongside) alongside();
      return;
    }
    const std::size_t i = job - 1;
    renderPage("pngcairo", run.folder + "/" + out[i].png, opt.width_px, opt.height_px, draws[i]);
    if (opt.svg)
      renderPage("svgcairo", run.folder + "/" + out[i].svg, opt.width_px, opt.height_px, draws[i]);
  });
  removeStaleFigures(dir, out);
  return out;
}

}  // namespace compasscal
