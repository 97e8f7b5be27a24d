#include "compasscal/io/truth_table.h"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "compasscal/io/atomic_file.h"
#include "compasscal/io/bounded_file.h"
#include "compasscal/core/conventions.h"
#include "compasscal/core/printable_text.h"
#include "compasscal/core/csv_text.h"
#include "compasscal/core/deviation_card.h"

namespace compasscal {

HeadingModel TruthRow::model() const {
  if (from_field && has_card) {
    const DeviationCard c = deviationCardFromPhysics(soft_iron, bf_nT, br_nT, mounting_deg);
    return HeadingModel::deviationCard(c.constant_deg, c.bf_nT, c.br_nT, c.soft_diag, c.soft_off,
                                       H_nT);
  }
  if (from_field) return HeadingModel::hardIron(bf_nT, br_nT, H_nT);
  // a sinusoid compass mounted off the package's axis: its constant too
  if (mounting_deg != 0) return HeadingModel::fiveTerm(mounting_deg, a_deg, b_deg, 0, 0);
  return HeadingModel::sinusoid(a_deg, b_deg);
}

HeadingModel TruthRow::upModel() const {
  return HeadingModel::hardIron(up_bf_nT, up_br_nT, H_nT);
}

void writeTruthCsv(const std::vector<TruthRow>& rows, const std::string& path) {
  AtomicTextFile f(path);
  auto& o = f.out();
  o << "station,time,lat,lon,segment,H_nT,bf_nT,br_nT,a_deg,b_deg,amp_deg,package,"
       "declination_deg,drift_m_s";
  bool any_up = false;
  for (const auto& r : rows) any_up = any_up || r.has_up;
  // the card's columns where a row has a card, or a sinusoid compass a
  // mounting offset (its constant, c0_deg = mounting_deg)
  bool any_card = false;
  for (const auto& r : rows) any_card = any_card || r.has_card || r.mounting_deg != 0;
  o << (any_up ? ",up_bf_nT,up_br_nT,up_a_deg,up_b_deg" : "");
  o << (any_card ? ",mounting_deg,S_ff,S_fs,S_sf,S_ss,c0_deg,a2_deg,b2_deg\n" : "\n");
  for (const auto& r : rows) {
    o << r.station << ',' << isoTime(r.time) << ',' << r.lat << ',' << r.lon << ','
      << csvField(r.segment) << ',' << r.H_nT << ',';
    if (r.from_field) o << r.bf_nT << ',' << r.br_nT << ',';
    else o << ",,";
    o << r.a_deg << ',' << r.b_deg << ',' << r.amp_deg << ',' << csvField(r.package) << ','
      << r.declination_deg << ',' << r.drift_ms;
    if (any_up && r.has_up)
      o << ',' << r.up_bf_nT << ',' << r.up_br_nT << ',' << r.up_a_deg << ',' << r.up_b_deg;
    else if (any_up)
      o << ",,,,";
    if (any_card && r.has_card) {
      o << ',' << r.mounting_deg;
      for (double e : r.soft_iron) o << ',' << e;
      o << ',' << r.c0_deg << ',' << r.a2_deg << ',' << r.b2_deg;
    } else if (any_card && !r.from_field && r.mounting_deg != 0) {
      o << ',' << r.mounting_deg << ",,,,," << r.c0_deg << ",0,0";
    } else if (any_card) {
      o << ",,,,,,,,";
    }
    o << '\n';
  }
  f.commit();
}

std::vector<TruthRow> readTruthCsv(const std::string& path) {
  const std::string not_regular = notARegularFile(path);  // (a FIFO would keep it waiting)
  if (!not_regular.empty()) throw std::runtime_error(path + ": cannot open truth file: " + not_regular);
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open truth file");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty truth file");
  const auto head = splitCsvLine(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* need : {"station", "time", "segment", "H_nT", "bf_nT", "br_nT",
                           "a_deg", "b_deg"})
    if (!col.count(need))
      throw std::runtime_error(path + ": missing column '" + need + "'");
  std::vector<TruthRow> rows;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const auto f = splitCsvLine(line);
    if (f.size() != head.size())
      throw std::runtime_error(path + ": line " + std::to_string(lineno) + ": expected " +
                               std::to_string(head.size()) + " fields, got " +
                               std::to_string(f.size()));
    auto get = [&](const char* k) { return f[col.at(k)]; };
    auto num = [&](const char* k) {
      const std::string s = get(k);
      try {
        std::size_t used = 0;
        const double v = std::stod(s, &used);
        if (used != s.size()) throw std::invalid_argument(s);
        return v;
      } catch (const std::exception&) {
        throw std::runtime_error(path + ": line " + std::to_string(lineno) +
                                 ": column " + k + ": not a number: " + quotedText(s));
      }
    };
    TruthRow r;
    r.station = static_cast<int>(num("station"));
    try {
      r.time = parseIsoTime(get("time"));
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ": line " + std::to_string(lineno) + ": " + e.what());
    }
    if (col.count("lat")) r.lat = num("lat");
    if (col.count("lon")) r.lon = num("lon");
    r.segment = get("segment");
    r.H_nT = num("H_nT");
    r.from_field = !get("bf_nT").empty();
    if (r.from_field) {
      r.bf_nT = num("bf_nT");
      r.br_nT = num("br_nT");
    }
    r.a_deg = num("a_deg");
    r.b_deg = num("b_deg");
    r.amp_deg = std::hypot(r.a_deg, r.b_deg);
    if (col.count("package")) r.package = get("package");
    if (col.count("declination_deg")) r.declination_deg = num("declination_deg");
    if (col.count("drift_m_s")) r.drift_ms = num("drift_m_s");
    if (col.count("up_a_deg") && !get("up_a_deg").empty()) {
      r.has_up = true;
      r.up_bf_nT = num("up_bf_nT");
      r.up_br_nT = num("up_br_nT");
      r.up_a_deg = num("up_a_deg");
      r.up_b_deg = num("up_b_deg");
    }
    if (col.count("mounting_deg") && !get("mounting_deg").empty() && !r.from_field) {
      // a sinusoid compass mounted off the package's axis: C = c0 + a cos + b sin
      r.mounting_deg = num("mounting_deg");
      r.c0_deg = r.mounting_deg;
      if (col.count("S_ff") && !get("S_ff").empty())
        throw std::runtime_error(path + ": line " + std::to_string(lineno) +
                                 ": soft iron (S_ff ...) needs bf_nT, br_nT");
    } else if (col.count("mounting_deg") && !get("mounting_deg").empty()) {
      r.has_card = true;
      r.mounting_deg = num("mounting_deg");
      const char* S[4] = {"S_ff", "S_fs", "S_sf", "S_ss"};
      for (int i = 0; i < 4; ++i) r.soft_iron[i] = num(S[i]);
      r.c0_deg = num("c0_deg");
      r.a2_deg = num("a2_deg");
      r.b2_deg = num("b2_deg");
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace compasscal
