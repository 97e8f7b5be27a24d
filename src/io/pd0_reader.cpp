// compasscal: RDI PD0 decoder (see include/compasscal/pd0_reader.h).
#include "compasscal/io/pd0_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "compasscal/core/conventions.h"

namespace compasscal {

namespace {

constexpr std::size_t kNpos = std::numeric_limits<std::size_t>::max();
constexpr std::size_t kMaxWarnings = 200;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Data-type ids of the blocks decoded here.
constexpr std::uint16_t kFixedLeader = 0x0000;
constexpr std::uint16_t kVariableLeader = 0x0080;
constexpr std::uint16_t kVelocity = 0x0100;
constexpr std::uint16_t kCorrelation = 0x0200;
constexpr std::uint16_t kEchoIntensity = 0x0300;
constexpr std::uint16_t kPercentGood = 0x0400;
constexpr std::uint16_t kBottomTrack = 0x0600;

// Minimum block lengths (bytes, id included) for the fields we read.
constexpr std::size_t kFixedMin = 42;      // through transmit lag distance
constexpr std::size_t kVariableMin = 34;   // through roll standard deviation
constexpr std::size_t kBottomMin = 44;     // through BT percent good

inline std::uint16_t u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::int16_t s16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(u16(p));
}
inline std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) |
         (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) |
         (static_cast<std::uint32_t>(p[3]) << 24);
}

std::string hex16(unsigned v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", v & 0xFFFFu);
  return buf;
}

class Decoder {
 public:
  Decoder(const std::uint8_t* data, std::size_t size, const std::string& source,
          Pd0File& out)
      : d_(data), n_(size), src_(source), out_(out), rep_(out.report) {}

  void run();

 private:
  // Header at p looks like an ensemble start: id, plausible byte count and
  // number of data types.  Needs 6 bytes.
  bool plausibleHeader(std::size_t p, std::size_t* nbytes) const;
  bool checksumOk(std::size_t p, std::size_t nbytes) const;
  // First q >= from where a complete ensemble with a valid checksum starts.
  std::size_t findValidEnsemble(std::size_t from);
  // Decode the checksum-verified ensemble at p; false if unusable.
  bool decodeEnsemble(std::size_t p, std::size_t nbytes, Pd0Ensemble* e);
  bool decodeFixed(const std::uint8_t* b, std::size_t len, std::size_t p,
                   Pd0Config* c);
  void warn(const std::string& msg);
  std::string at(std::size_t p) const;

  const std::uint8_t* d_;
  std::size_t n_;
  const std::string& src_;
  Pd0File& out_;
  Pd0DecodeReport& rep_;
  bool have_config_ = false;
  std::size_t suppressed_ = 0;
  std::vector<std::uint16_t> prefix_;  // running byte sums, built on first resync
};

void Decoder::warn(const std::string& msg) {
  if (rep_.warnings.size() < kMaxWarnings) {
    rep_.warnings.push_back(msg);
  } else {
    ++suppressed_;
  }
}

std::string Decoder::at(std::size_t p) const {
  std::ostringstream s;
  s << src_ << ": ensemble #" << (out_.ensembles.size() + 1) << " at byte offset " << p
    << ": ";
  return s.str();
}

bool Decoder::plausibleHeader(std::size_t p, std::size_t* nbytes) const {
  if (p + 6 > n_ || d_[p] != 0x7F || d_[p + 1] != 0x7F) return false;
  const std::size_t nb = u16(d_ + p + 2);
  const std::size_t ntypes = d_[p + 5];
  if (ntypes < 1 || ntypes > 64) return false;
  if (nb < 6 + 2 * ntypes + 2) return false;
  *nbytes = nb;
  return true;
}

bool Decoder::checksumOk(std::size_t p, std::size_t nbytes) const {
  unsigned sum = 0;
  const std::uint8_t* b = d_ + p;
  for (std::size_t i = 0; i < nbytes; ++i) sum += b[i];
  return (sum & 0xFFFFu) == u16(b + nbytes);
}

std::size_t Decoder::findValidEnsemble(std::size_t from) {
  // Candidate headers may announce up to 64 KiB each; with running sums
  // (mod 65536, all a PD0 checksum needs) every candidate costs O(1), so a
  // resync is linear in the bytes it passes however hostile the input.
  if (prefix_.empty()) {
    prefix_.resize(n_ + 1);
    std::uint16_t s = 0;
    prefix_[0] = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      s = static_cast<std::uint16_t>(s + d_[i]);
      prefix_[i + 1] = s;
    }
  }
  for (std::size_t q = from; q + 6 <= n_; ++q) {
    if (d_[q] != 0x7F || d_[q + 1] != 0x7F) continue;
    std::size_t nb = 0;
    if (!plausibleHeader(q, &nb)) continue;
    if (q + nb + 2 > n_) continue;
    const std::uint16_t sum = static_cast<std::uint16_t>(prefix_[q + nb] - prefix_[q]);
    if (sum == u16(d_ + q + nb)) return q;
  }
  return kNpos;
}

void Decoder::run() {
  rep_.bytes = n_;
  std::size_t p = 0;
  while (p < n_) {
    std::size_t nbytes = 0;
    const bool header = plausibleHeader(p, &nbytes);
    if (header && p + nbytes + 2 <= n_) {
      if (checksumOk(p, nbytes)) {
        Pd0Ensemble e;
        if (decodeEnsemble(p, nbytes, &e)) {
          out_.ensembles.push_back(std::move(e));
        } else {
          ++rep_.malformed_ensembles;
        }
        p += nbytes + 2;
        continue;
      }
      ++rep_.checksum_failures;
      {
        const unsigned stored = u16(d_ + p + nbytes);
        unsigned sum = 0;
        for (std::size_t i = 0; i < nbytes; ++i) sum += d_[p + i];
        std::ostringstream s;
        s << at(p) << "checksum mismatch (stored " << hex16(stored)
          << ", computed " << hex16(sum) << " over " << nbytes
          << " bytes); ensemble skipped";
        warn(s.str());
      }
      const std::size_t q = findValidEnsemble(p + 2);
      if (q == kNpos) {
        rep_.skipped_bytes += n_ - p;
        std::ostringstream s;
        s << src_ << ": byte offset " << p
          << ": no valid ensemble follows the bad one; " << (n_ - p)
          << " bytes to the end of the file skipped";
        warn(s.str());
        break;
      }
      if (q != p + nbytes + 2) {
        ++rep_.resyncs;
        rep_.skipped_bytes += q - p;
        std::ostringstream s;
        s << src_ << ": byte offset " << p << ": resynchronised on the header at byte offset " << q
          << " (" << (q - p) << " bytes skipped)";
        warn(s.str());
      }
      p = q;
      continue;
    }
    // Not a complete ensemble here: either an incomplete last one, or junk /
    // a false header in the middle.  Look for the next valid ensemble.
    const std::size_t q = findValidEnsemble(p + 1);
    if (q == kNpos) {
      if (header) {
        rep_.truncated_trailing_bytes = n_ - p;
        std::ostringstream s;
        s << at(p) << "truncated: the header announces " << (nbytes + 2)
          << " bytes with checksum, only " << (n_ - p) << " remain";
        warn(s.str());
      } else {
        rep_.skipped_bytes += n_ - p;
        std::ostringstream s;
        s << src_ << ": byte offset " << p << ": " << (n_ - p)
          << " trailing bytes hold no complete PD0 ensemble";
        warn(s.str());
      }
      break;
    }
    ++rep_.resyncs;
    rep_.skipped_bytes += q - p;
    std::ostringstream s;
    s << src_ << ": byte offset " << p << ": "
      << (header ? "header announces an ensemble running past the end of the file"
                 : "no valid ensemble header")
      << "; resynchronised on the header at byte offset " << q << " ("
      << (q - p) << " bytes skipped)";
    warn(s.str());
    p = q;
  }
  if (suppressed_ > 0) {
    std::ostringstream s;
    s << src_ << ": " << suppressed_ << " further warnings suppressed";
    rep_.warnings.push_back(s.str());
  }
  rep_.ensembles_decoded = out_.ensembles.size();
  // The up/down bit follows the tilt sensor ping by ping (instruments on deck
  // before a deployment report the other way): the file's orientation is the
  // majority of its ensembles.
  std::size_t up = 0;
  for (const Pd0Ensemble& e : out_.ensembles) up += e.looks_up ? 1 : 0;
  if (!out_.ensembles.empty()) out_.config.looks_up = 2 * up > out_.ensembles.size();
}

bool Decoder::decodeFixed(const std::uint8_t* b, std::size_t len, std::size_t p,
                          Pd0Config* c) {
  if (len < kFixedMin) {
    std::ostringstream s;
    s << at(p) << "fixed leader has " << len << " bytes, needs at least " << kFixedMin;
    warn(s.str());
    return false;
  }
  c->firmware_version = b[2];
  c->firmware_revision = b[3];
  c->system_config = u16(b + 4);
  const unsigned lsb = b[4], msb = b[5];
  static const double kFreq[8] = {75, 150, 300, 600, 1200, 2400, 0, 0};
  c->frequency_khz = kFreq[lsb & 0x07];
  c->convex = (lsb & 0x08) != 0;
  c->looks_up = (lsb & 0x80) != 0;
  static const double kAngle[4] = {15, 20, 30, 0};
  c->beam_angle_deg = kAngle[msb & 0x03];
  if ((msb & 0x03) == 3 && len >= 59) c->beam_angle_deg = b[58];
  c->real_data = b[6] == 0;
  c->beams = b[8];
  c->cells = b[9];
  c->pings_per_ensemble = u16(b + 10);
  c->cell_size_m = u16(b + 12) * 0.01;
  c->blank_m = u16(b + 14) * 0.01;
  c->profiling_mode = b[16];
  c->low_corr_threshold = b[17];
  c->code_repetitions = b[18];
  c->percent_good_min = b[19];
  c->error_velocity_max_m_s = u16(b + 20) * 0.001;
  c->coord_transform = b[25];
  c->coordinates = static_cast<Pd0Coordinates>((b[25] >> 3) & 0x03);
  c->tilts_used = (b[25] & 0x04) != 0;
  c->three_beam_used = (b[25] & 0x02) != 0;
  c->bin_mapping = (b[25] & 0x01) != 0;
  c->heading_alignment_deg = s16(b + 26) * 0.01;
  c->heading_bias_deg = s16(b + 28) * 0.01;
  c->sensor_source = b[30];
  c->sensors_available = b[31];
  c->bin1_distance_m = u16(b + 32) * 0.01;
  c->transmit_pulse_m = u16(b + 34) * 0.01;
  c->transmit_lag_m = u16(b + 40) * 0.01;
  if (len >= 53) {
    c->bandwidth = u16(b + 50);
    c->system_power = b[52];
  }
  if (len >= 58) c->serial_number = u32(b + 54);
  if (c->beams < 1 || c->beams > 8 || c->cells < 1) {
    std::ostringstream s;
    s << at(p) << "fixed leader gives " << c->beams << " beams and " << c->cells
      << " cells (need 1..8 beams, >= 1 cell)";
    warn(s.str());
    return false;
  }
  return true;
}

bool Decoder::decodeEnsemble(std::size_t p, std::size_t nbytes, Pd0Ensemble* e) {
  const std::uint8_t* ens = d_ + p;
  const std::size_t ntypes = ens[5];
  const std::size_t first = 6 + 2 * ntypes;
  struct Block {
    std::size_t off, len;
    std::uint16_t id;
  };
  std::vector<std::size_t> offs(ntypes);
  for (std::size_t i = 0; i < ntypes; ++i) {
    offs[i] = u16(ens + 6 + 2 * i);
    if (offs[i] < first || offs[i] + 2 > nbytes) {
      std::ostringstream s;
      s << at(p) << "data type " << (i + 1) << " has offset " << offs[i]
        << " outside [" << first << ", " << (nbytes - 2) << "]; ensemble skipped";
      warn(s.str());
      return false;
    }
  }
  std::vector<std::size_t> sorted = offs;
  std::sort(sorted.begin(), sorted.end());
  std::vector<Block> blocks;
  blocks.reserve(ntypes);
  for (std::size_t i = 0; i < ntypes; ++i) {
    auto it = std::upper_bound(sorted.begin(), sorted.end(), offs[i]);
    const std::size_t end = it == sorted.end() ? nbytes : *it;
    blocks.push_back({offs[i], end - offs[i], u16(ens + offs[i])});
  }
  const Block* fixed = nullptr;
  const Block* var = nullptr;
  for (const Block& b : blocks) {
    if (b.id == kFixedLeader && !fixed) fixed = &b;
    if (b.id == kVariableLeader && !var) var = &b;
  }
  if (!fixed || !var) {
    warn(at(p) + std::string("no ") + (!fixed ? "fixed" : "variable") +
         " leader; ensemble skipped");
    return false;
  }
  Pd0Config cfg;
  if (!decodeFixed(ens + fixed->off, fixed->len, p, &cfg)) return false;
  if (!have_config_) {
    out_.config = cfg;
    have_config_ = true;
  } else {
    const Pd0Config& c0 = out_.config;
    if (cfg.beams != c0.beams || cfg.cells != c0.cells ||
        cfg.coord_transform != c0.coord_transform ||
        (cfg.system_config & 0xFF7Fu) != (c0.system_config & 0xFF7Fu) ||
        cfg.cell_size_m != c0.cell_size_m) {
      std::ostringstream s;
      s << at(p) << "configuration changed (" << cfg.beams << " beams, " << cfg.cells
        << " cells, EX " << unsigned(cfg.coord_transform) << ", system config "
        << hex16(cfg.system_config) << "; first ensemble: " << c0.beams << ", "
        << c0.cells << ", EX " << unsigned(c0.coord_transform) << ", "
        << hex16(c0.system_config) << "); ensemble skipped";
      warn(s.str());
      return false;
    }
  }
  const std::size_t nb = static_cast<std::size_t>(cfg.beams);
  const std::size_t nc = static_cast<std::size_t>(cfg.cells);
  const std::size_t ncb = nb * nc;

  e->byte_offset = p;
  e->looks_up = cfg.looks_up;
  // ---- variable leader
  const std::uint8_t* v = ens + var->off;
  const std::size_t vlen = var->len;
  if (vlen < kVariableMin) {
    std::ostringstream s;
    s << at(p) << "variable leader has " << vlen << " bytes, needs at least "
      << kVariableMin << "; ensemble skipped";
    warn(s.str());
    return false;
  }
  e->number = u16(v + 2) | (static_cast<std::uint32_t>(v[11]) << 16);
  {
    int year = -1;
    int month = v[5], day = v[6], hour = v[7], minute = v[8], sec = v[9], hund = v[10];
    if (vlen >= 65 && v[57] >= 19 && v[57] <= 21) {
      year = v[57] * 100 + v[58];
      month = v[59];
      day = v[60];
      hour = v[61];
      minute = v[62];
      sec = v[63];
      hund = v[64];
    } else {
      const int yy = v[4];
      year = yy < 80 ? 2000 + yy : 1900 + yy;  // RDI 2-digit year, pivot 1980
    }
    static const int kDays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    if (year > 2200 || month < 1 || month > 12 || day < 1 || day > kDays[month - 1] ||
        hour > 23 || minute > 59 || sec > 59 || hund > 99) {
      e->time = kNaN;
      std::ostringstream s;
      s << at(p) << "real-time clock " << year << "-" << month << "-" << day << " "
        << hour << ":" << minute << ":" << sec << "." << hund
        << " is not a valid date; time set to NaN";
      warn(s.str());
    } else {
      e->time = utcSeconds(year, month, day, hour, minute, sec + hund * 0.01);
    }
  }
  e->bit_result = u16(v + 12);
  e->sound_speed_m_s = u16(v + 14);
  e->depth_m = u16(v + 16) * 0.1;
  e->heading_deg = u16(v + 18) * 0.01;
  e->pitch_deg = s16(v + 20) * 0.01;
  e->roll_deg = s16(v + 22) * 0.01;
  e->salinity_ppt = u16(v + 24);
  e->temperature_c = s16(v + 26) * 0.01;
  e->heading_std_deg = v[31];
  e->pitch_std_deg = v[32] * 0.1;
  e->roll_std_deg = v[33] * 0.1;
  e->error_status = vlen >= 46 ? u32(v + 42) : 0;
  if (vlen >= 56) {
    // RDI documents an unsigned count of decapascals, but instruments record
    // small negative offsets near the surface as two's complement: signed.
    e->pressure_dbar = static_cast<std::int32_t>(u32(v + 48)) * 0.001;  // daPa -> dbar
    e->pressure_variance_dbar = static_cast<std::int32_t>(u32(v + 52)) * 0.001;
  } else {
    e->pressure_dbar = kNaN;
    e->pressure_variance_dbar = kNaN;
  }
  e->attitude_ok = std::fabs(e->pitch_deg) <= 90.0 && std::fabs(e->roll_deg) <= 90.0 &&
                   e->heading_deg >= 0.0 && e->heading_deg <= 360.0;
  if (!e->attitude_ok) {
    ++rep_.impossible_attitude;
    std::ostringstream s;
    s << at(p) << "(record number " << e->number << ") impossible attitude: heading "
      << e->heading_deg << ", pitch " << e->pitch_deg << ", roll " << e->roll_deg
      << " deg; flagged";
    warn(s.str());
  }

  // ---- profile arrays (present or not, always sized cells x beams)
  e->velocity_mm_s.assign(ncb, std::numeric_limits<float>::quiet_NaN());
  e->correlation.assign(ncb, 0);
  e->echo_intensity.assign(ncb, 0);
  e->percent_good.assign(ncb, 0);
  e->bt_range_m.fill(0.0);
  e->bt_velocity_mm_s.fill(kNaN);
  auto shortBlock = [&](const char* what, std::size_t have, std::size_t need) {
    std::ostringstream s;
    s << at(p) << what << " block has " << have << " bytes, needs " << need
      << " for " << nc << " cells x " << nb << " beams; block ignored";
    warn(s.str());
  };
  for (const Block& b : blocks) {
    const std::uint8_t* q = ens + b.off + 2;
    switch (b.id) {
      case kVelocity:
        if (b.len < 2 + 2 * ncb) {
          shortBlock("velocity", b.len, 2 + 2 * ncb);
          break;
        }
        for (std::size_t i = 0; i < ncb; ++i) {
          const std::int16_t raw = s16(q + 2 * i);
          e->velocity_mm_s[i] = raw == -32768 ? std::numeric_limits<float>::quiet_NaN()
                                              : static_cast<float>(raw);
        }
        e->has_velocity = true;
        break;
      case kCorrelation:
      case kEchoIntensity:
      case kPercentGood: {
        const char* what = b.id == kCorrelation     ? "correlation"
                           : b.id == kEchoIntensity ? "echo intensity"
                                                    : "percent good";
        if (b.len < 2 + ncb) {
          shortBlock(what, b.len, 2 + ncb);
          break;
        }
        std::vector<std::uint8_t>& dst = b.id == kCorrelation     ? e->correlation
                                         : b.id == kEchoIntensity ? e->echo_intensity
                                                                  : e->percent_good;
        std::copy(q, q + ncb, dst.begin());
        break;
      }
      case kBottomTrack: {
        if (b.len < kBottomMin) {
          std::ostringstream s;
          s << at(p) << "bottom-track block has " << b.len << " bytes, needs "
            << kBottomMin << "; block ignored";
          warn(s.str());
          break;
        }
        const std::uint8_t* t = ens + b.off;
        for (int k = 0; k < 4; ++k) {
          double range_cm = u16(t + 16 + 2 * k);
          if (b.len >= 81) range_cm += 65536.0 * t[77 + k];
          e->bt_range_m[k] = range_cm * 0.01;
          const std::int16_t raw = s16(t + 24 + 2 * k);
          e->bt_velocity_mm_s[k] = raw == -32768 ? kNaN : static_cast<double>(raw);
          e->bt_correlation[k] = t[32 + k];
          e->bt_amplitude[k] = t[36 + k];
          e->bt_percent_good[k] = t[40 + k];
        }
        e->has_bottom_track = true;
        break;
      }
      default:
        break;
    }
  }
  return true;
}

}  // namespace

Pd0Error::Pd0Error(const std::string& source, std::size_t byte_offset,
                   const std::string& problem)
    : std::runtime_error(source + ": byte offset " + std::to_string(byte_offset) +
                         ": " + problem),
      source_(source),
      byte_offset_(byte_offset) {}

const char* coordinatesName(Pd0Coordinates c) {
  switch (c) {
    case Pd0Coordinates::Beam: return "beam";
    case Pd0Coordinates::Instrument: return "inst";
    case Pd0Coordinates::Ship: return "ship";
    case Pd0Coordinates::Earth: return "earth";
  }
  return "unknown";
}

Pd0File decodePd0(const std::uint8_t* data, std::size_t size, const std::string& source) {
  if (size == 0 || data == nullptr) throw Pd0Error(source, 0, "empty input, no PD0 data");
  Pd0File out;
  out.source = source;
  Decoder dec(data, size, source, out);
  dec.run();
  if (out.ensembles.empty()) {
    std::size_t first = 0;
    while (first + 1 < size && !(data[first] == 0x7F && data[first + 1] == 0x7F)) ++first;
    std::ostringstream s;
    if (first + 1 >= size) {
      s << "not a PD0 file: no ensemble header id 0x7F7F in " << size << " bytes";
      throw Pd0Error(source, 0, s.str());
    }
    s << "no decodable PD0 ensemble in " << size << " bytes (first header id at byte offset "
      << first << "; " << out.report.checksum_failures << " checksum failures, "
      << out.report.malformed_ensembles << " malformed ensembles, "
      << out.report.truncated_trailing_bytes << " truncated trailing bytes)";
    if (!out.report.warnings.empty()) s << "; first problem: " << out.report.warnings.front();
    throw Pd0Error(source, first, s.str());
  }
  return out;
}

Pd0File readPd0File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Pd0Error(path, 0, std::string("cannot open: ") + std::strerror(errno));
  std::vector<std::uint8_t> buf;
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end >= 0) {  // a regular file: one read of its size
    in.seekg(0, std::ios::beg);
    buf.resize(static_cast<std::size_t>(end));
    in.read(reinterpret_cast<char*>(buf.data()), end);
    buf.resize(static_cast<std::size_t>(in.gcount()));
  } else {  // not seekable (pipe): read as a stream
    in.clear();
    buf.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (in.bad()) throw Pd0Error(path, buf.size(), "read error");
  if (buf.empty()) throw Pd0Error(path, 0, "file is empty, no PD0 data");
  return decodePd0(buf.data(), buf.size(), path);
}

}  // namespace compasscal
