// compasscal: RDI PD0 decoder (see include/compasscal/io/pd0_reader.h).
#include "compasscal/io/pd0_reader.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>

#include "compasscal/core/conventions.h"
#include "compasscal/io/bounded_file.h"
#include "compasscal/io/pd0_layout.h"

namespace compasscal {

namespace {

constexpr std::size_t kNpos = std::numeric_limits<std::size_t>::max();
constexpr std::size_t kMaxWarnings = 200;
constexpr std::size_t kMaxDistinctConfigChanges = 20;  ///< said one by one; the rest together
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The Y2K and pre-Y2K clocks of an ensemble agree within this (s): both
/// are written from one clock, so more is an edited or a faulty clock.
constexpr double kClockAgreementS = 1.0;

using pd0::s16;
using pd0::u16;
using pd0::u32;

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
  struct Block {
    std::size_t off, len;  ///< from the ensemble start; to the next block
    std::uint16_t id;
  };
  struct BlockList {
    std::array<Block, pd0::Header::kMaxDataTypes> blocks;
    std::size_t count = 0;
    const Block* fixed = nullptr;     ///< first fixed leader
    const Block* variable = nullptr;  ///< first variable leader
  };
  // The data types of the ensemble at p with their lengths; false (and a
  // warning) if an offset is out of range or a leader is missing.
  bool locateBlocks(std::size_t p, std::size_t nbytes, BlockList* list);
  bool decodeFixed(const std::uint8_t* b, std::size_t len, std::size_t p,
                   Pd0Config* c);
  // Keeps the first ensemble's configuration; false if cfg differs from it
  // (counted in config_changes_, said once per change at the end).
  bool acceptConfig(std::size_t p, const Pd0Config& cfg);
  // One warning per distinct configuration change: its ensembles' count and
  // range (file positions and byte offsets).
  void sayConfigChanges();
  // Seconds since 1970 UTC of the leader's clock, NaN (and a warning) if invalid.
  double decodeClock(const std::uint8_t* v, std::size_t vlen, std::size_t p);
  // The disagreeing clocks, said once per file (nothing if none).
  void sayClockDisagreement();
  bool decodeVariable(const Block& var, std::size_t p, Pd0Ensemble* e);
  void decodeProfiles(const BlockList& list, std::size_t p, Pd0Ensemble* e);
  void decodeBottomTrack(const Block& b, std::size_t p, Pd0Ensemble* e);
  void warn(const std::string& msg);
  std::string at(std::size_t p) const;

  const std::uint8_t* d_;
  std::size_t n_;
  const std::string& src_;
  Pd0File& out_;
  Pd0DecodeReport& rep_;
  bool have_config_ = false;
  std::size_t suppressed_ = 0;
  /// Ensembles met so far (complete headers, whether decoded, skipped or
  /// with a bad checksum): the file position `at` names, 1-based.
  std::size_t position_ = 0;
  /// The ensembles skipped for one configuration change.
  struct ConfigChange {
    std::string what;  ///< the fields that differ, first value -> this one
    std::size_t count = 0, first = 0, last = 0, first_offset = 0, last_offset = 0;
  };
  std::vector<ConfigChange> config_changes_;
  /// Ensembles whose two clocks (Y2K and pre-Y2K RTC, both valid dates)
  /// differ by more than kClockAgreementS (the Y2K one is used), the first's
  /// position and its two clocks as recorded.
  std::size_t clock_disagreements_ = 0, first_disagreement_ = 0;
  std::string first_clocks_;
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
  s << src_ << ": ensemble #" << position_ << " at byte offset " << p << ": ";
  return s.str();
}

bool Decoder::plausibleHeader(std::size_t p, std::size_t* nbytes) const {
  using H = pd0::Header;
  if (p + H::kMinBytes > n_ || d_[p] != H::kIdByte || d_[p + 1] != H::kIdByte) return false;
  const std::size_t nb = u16(d_ + p + H::kByteCount);
  const std::size_t ntypes = d_[p + H::kDataTypes];
  if (ntypes < 1 || ntypes > H::kMaxDataTypes) return false;
  if (nb < H::bytes(ntypes) + 2) return false;
  *nbytes = nb;
  return true;
}

bool Decoder::checksumOk(std::size_t p, std::size_t nbytes) const {
  return pd0::checksum(d_ + p, nbytes) == u16(d_ + p + nbytes);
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
  for (std::size_t q = from; q + pd0::Header::kMinBytes <= n_; ++q) {
    if (d_[q] != pd0::Header::kIdByte || d_[q + 1] != pd0::Header::kIdByte) continue;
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
      ++position_;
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
        const unsigned sum = pd0::checksum(d_ + p, nbytes);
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
        ++position_;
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
  sayConfigChanges();
  sayClockDisagreement();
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
  using F = pd0::FixedLeader;
  if (len < F::kMinBytes) {
    std::ostringstream s;
    s << at(p) << "fixed leader has " << len << " bytes, needs at least " << F::kMinBytes;
    warn(s.str());
    return false;
  }
  c->firmware_version = b[F::kFirmwareVersion];
  c->firmware_revision = b[F::kFirmwareRevision];
  c->system_config = u16(b + F::kSystemConfig);
  const unsigned lsb = b[F::kSystemConfig], msb = b[F::kSystemConfig + 1];
  static const double kFreq[8] = {75, 150, 300, 600, 1200, 2400, 0, 0};
  c->frequency_khz = kFreq[lsb & 0x07];
  c->convex = (lsb & 0x08) != 0;
  c->looks_up = (lsb & 0x80) != 0;
  static const double kAngle[4] = {15, 20, 30, 0};
  c->beam_angle_deg = kAngle[msb & 0x03];
  if ((msb & 0x03) == 3 && len >= F::kBytes) c->beam_angle_deg = b[F::kBeamAngle];
  c->real_data = b[F::kRealSimFlag] == 0;
  c->beams = b[F::kBeams];
  c->cells = b[F::kCells];
  c->pings_per_ensemble = u16(b + F::kPingsPerEnsemble);
  c->cell_size_m = u16(b + F::kCellSize) * F::kCmToM;
  c->blank_m = u16(b + F::kBlank) * F::kCmToM;
  c->profiling_mode = b[F::kProfilingMode];
  c->low_corr_threshold = b[F::kLowCorrThreshold];
  c->code_repetitions = b[F::kCodeRepetitions];
  c->percent_good_min = b[F::kPercentGoodMin];
  c->error_velocity_max_m_s = u16(b + F::kErrorVelocityMax) * F::kMmSToMS;
  const std::uint8_t ex = b[F::kCoordTransform];
  c->coord_transform = ex;
  c->coordinates = static_cast<Pd0Coordinates>((ex >> 3) & 0x03);
  c->tilts_used = (ex & 0x04) != 0;
  c->three_beam_used = (ex & 0x02) != 0;
  c->bin_mapping = (ex & 0x01) != 0;
  c->heading_alignment_deg = s16(b + F::kHeadingAlignment) * F::kCentiDegToDeg;
  c->heading_bias_deg = s16(b + F::kHeadingBias) * F::kCentiDegToDeg;
  c->sensor_source = b[F::kSensorSource];
  c->sensors_available = b[F::kSensorsAvailable];
  c->bin1_distance_m = u16(b + F::kBin1Distance) * F::kCmToM;
  c->transmit_pulse_m = u16(b + F::kTransmitPulse) * F::kCmToM;
  c->transmit_lag_m = u16(b + F::kTransmitLag) * F::kCmToM;
  if (len >= F::kBytesWithPower) {
    c->bandwidth = u16(b + F::kBandwidth);
    c->system_power = b[F::kSystemPower];
  }
  if (len >= F::kBytesWithSerial) c->serial_number = u32(b + F::kSerialNumber);
  if (c->beams < 1 || c->beams > 8 || c->cells < 1) {
    std::ostringstream s;
    s << at(p) << "fixed leader gives " << c->beams << " beams and " << c->cells
      << " cells (need 1..8 beams, >= 1 cell)";
    warn(s.str());
    return false;
  }
  return true;
}

bool Decoder::locateBlocks(std::size_t p, std::size_t nbytes, BlockList* list) {
  const std::uint8_t* ens = d_ + p;
  const std::size_t ntypes = ens[pd0::Header::kDataTypes];
  const std::size_t first = pd0::Header::bytes(ntypes);
  std::array<std::size_t, pd0::Header::kMaxDataTypes> offs{}, sorted{};
  for (std::size_t i = 0; i < ntypes; ++i) {
    offs[i] = u16(ens + pd0::Header::kOffsets + 2 * i);
    if (offs[i] < first || offs[i] + 2 > nbytes) {
      std::ostringstream s;
      s << at(p) << "data type " << (i + 1) << " has offset " << offs[i]
        << " outside [" << first << ", " << (nbytes - 2) << "]; ensemble skipped";
      warn(s.str());
      return false;
    }
  }
  std::copy(offs.begin(), offs.begin() + ntypes, sorted.begin());
  std::sort(sorted.begin(), sorted.begin() + ntypes);
  list->count = ntypes;
  list->fixed = list->variable = nullptr;
  for (std::size_t i = 0; i < ntypes; ++i) {
    auto it = std::upper_bound(sorted.begin(), sorted.begin() + ntypes, offs[i]);
    const std::size_t end = it == sorted.begin() + ntypes ? nbytes : *it;
    list->blocks[i] = {offs[i], end - offs[i], u16(ens + offs[i])};
  }
  for (std::size_t i = 0; i < ntypes; ++i) {
    const Block& b = list->blocks[i];
    if (b.id == pd0::kFixedLeaderId && !list->fixed) list->fixed = &b;
    if (b.id == pd0::kVariableLeaderId && !list->variable) list->variable = &b;
  }
  if (!list->fixed || !list->variable) {
    warn(at(p) + std::string("no ") + (!list->fixed ? "fixed" : "variable") +
         " leader; ensemble skipped");
    return false;
  }
  return true;
}

/// A bin-1 distance that moves by more than this fraction of the cell size
/// is a configuration change; some firmware adjusts it by centimetres from
/// one ensemble to the next (a real 4 m-cell file: 5.97 to 6.04 m), which
/// moves no cell by a tenth of its length.
constexpr double kBin1MoveCells = 0.1;

bool bin1Moved(const Pd0Config& c0, const Pd0Config& cfg) {
  return std::fabs(cfg.bin1_distance_m - c0.bin1_distance_m) > kBin1MoveCells * c0.cell_size_m;
}

/// The fields compared between ensembles: those that set the cells'
/// geometry (beams, cells, EX, system configuration, cell size, beam angle,
/// blank, bin-1 distance) or the heading (EA, EB, the heading's source).
/// (compared field by field before configDifference describes them: that
/// costs a string per ensemble)
bool sameConfig(const Pd0Config& c0, const Pd0Config& cfg) {
  return cfg.beams == c0.beams && cfg.cells == c0.cells &&
         cfg.coord_transform == c0.coord_transform &&
         (cfg.system_config & 0xFF7Fu) == (c0.system_config & 0xFF7Fu) &&
         cfg.cell_size_m == c0.cell_size_m && cfg.beam_angle_deg == c0.beam_angle_deg &&
         cfg.blank_m == c0.blank_m && !bin1Moved(c0, cfg) &&
         cfg.heading_alignment_deg == c0.heading_alignment_deg &&
         cfg.heading_bias_deg == c0.heading_bias_deg &&
         cfg.headingFromSensor() == c0.headingFromSensor();
}

/// What differs between the first ensemble's configuration c0 and cfg, as
/// "field first -> this" parts ("" if nothing compared differs).
std::string configDifference(const Pd0Config& c0, const Pd0Config& cfg) {
  std::ostringstream s;
  auto part = [&s](const char* field, const std::string& a, const std::string& b) {
    if (a == b) return;
    s << (s.tellp() > 0 ? ", " : "") << field << " " << a << " -> " << b;
  };
  part("beams", std::to_string(c0.beams), std::to_string(cfg.beams));
  part("cells (WN)", std::to_string(c0.cells), std::to_string(cfg.cells));
  part("coordinate transformation (EX)", std::to_string(unsigned(c0.coord_transform)),
       std::to_string(unsigned(cfg.coord_transform)));
  // (bit 7, the facing, follows the tilt sensor ping by ping: not compared)
  part("system configuration", hex16(c0.system_config & 0xFF7Fu),
       hex16(cfg.system_config & 0xFF7Fu));
  part("cell size (WS) m", numberText(c0.cell_size_m), numberText(cfg.cell_size_m));
  part("beam angle deg", numberText(c0.beam_angle_deg), numberText(cfg.beam_angle_deg));
  part("blank after transmit (WF) m", numberText(c0.blank_m), numberText(cfg.blank_m));
  if (bin1Moved(c0, cfg))
    part("bin-1 distance m", numberText(c0.bin1_distance_m), numberText(cfg.bin1_distance_m));
  part("heading alignment (EA) deg", numberText(c0.heading_alignment_deg),
       numberText(cfg.heading_alignment_deg));
  part("heading bias (EB) deg", numberText(c0.heading_bias_deg),
       numberText(cfg.heading_bias_deg));
  auto source = [](const Pd0Config& c) { return std::string(c.headingFromSensor() ? "compass" : "EH"); };
  part("heading source (EZ)", source(c0), source(cfg));
  return s.str();
}

bool Decoder::acceptConfig(std::size_t p, const Pd0Config& cfg) {
  if (!have_config_) {
    out_.config = cfg;
    have_config_ = true;
    return true;
  }
  const Pd0Config& c0 = out_.config;
  if (sameConfig(c0, cfg)) return true;
  std::string what = configDifference(c0, cfg);
  if (what.empty()) return true;
  auto it = std::find_if(config_changes_.begin(), config_changes_.end(),
                         [&](const ConfigChange& c) { return c.what == what; });
  // (a file whose every ensemble is another configuration would otherwise
  // cost a search over all of them per ensemble)
  if (it == config_changes_.end() && config_changes_.size() >= kMaxDistinctConfigChanges) {
    what = "other fields or values than the changes above";
    it = std::find_if(config_changes_.begin(), config_changes_.end(),
                      [&](const ConfigChange& c) { return c.what == what; });
  }
  if (it == config_changes_.end()) {
    config_changes_.push_back({what, 0, position_, position_, p, p});
    it = config_changes_.end() - 1;
  }
  ++it->count;
  it->last = position_;
  it->last_offset = p;
  ++rep_.config_changed_ensembles;
  return false;
}

void Decoder::sayConfigChanges() {
  for (const ConfigChange& c : config_changes_) {
    std::ostringstream s;
    s << src_ << ": " << c.count << (c.count == 1 ? " ensemble" : " ensembles") << " (#" << c.first;
    if (c.count > 1) s << " to #" << c.last;
    s << ", byte offsets " << c.first_offset;
    if (c.count > 1) s << " to " << c.last_offset;
    s << ") skipped: configuration changed from the first ensemble's (" << c.what << ")";
    warn(s.str());
  }
}

namespace {
/// One recorded clock's fields (year in full).
struct ClockFields {
  int year, month, day, hour, minute, sec, hund;
};

bool leapYear(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

/// A date and time that exists: 29 February only in a leap year.
bool validClock(const ClockFields& c) {
  static const int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (c.year > 2200 || c.month < 1 || c.month > 12 || c.day < 1) return false;
  const int days = kDays[c.month - 1] + (c.month == 2 && leapYear(c.year) ? 1 : 0);
  return c.day <= days && c.hour <= 23 && c.minute <= 59 && c.sec <= 59 && c.hund <= 99;
}

double clockSeconds(const ClockFields& c) {
  return utcSeconds(c.year, c.month, c.day, c.hour, c.minute, c.sec + c.hund * 0.01);
}

/// As recorded, zero-padded: 2015-13-12 09:07:51.01
std::string clockText(const ClockFields& c) {
  char clock[64];
  std::snprintf(clock, sizeof clock, "%04d-%02d-%02d %02d:%02d:%02d.%02d", c.year, c.month, c.day,
                c.hour, c.minute, c.sec, c.hund);
  return clock;
}
}  // namespace

double Decoder::decodeClock(const std::uint8_t* v, std::size_t vlen, std::size_t p) {
  using V = pd0::VariableLeader;
  const std::uint8_t* rtc = v + V::kRtc;
  const ClockFields pre{rtc[0] < 80 ? 2000 + rtc[0] : 1900 + rtc[0],  // RDI 2-digit year, pivot 1980
                        rtc[1], rtc[2], rtc[3], rtc[4], rtc[5], rtc[6]};
  ClockFields c = pre;
  const std::uint8_t* y2k = v + V::kRtcY2k;
  const bool has_y2k = vlen >= V::kBytes && y2k[0] >= 19 && y2k[0] <= 21;
  if (has_y2k) c = {y2k[0] * 100 + y2k[1], y2k[2], y2k[3], y2k[4], y2k[5], y2k[6], y2k[7]};
  if (!validClock(c)) {
    warn(at(p) + "real-time clock " + clockText(c) + " is not a valid date; time set to NaN");
    return kNaN;
  }
  const double t = clockSeconds(c);
  if (has_y2k && validClock(pre) && std::fabs(t - clockSeconds(pre)) > kClockAgreementS &&
      clock_disagreements_++ == 0) {
    first_disagreement_ = position_;
    first_clocks_ = "Y2K " + clockText(c) + ", RTC " + clockText(pre);
  }
  return t;
}

void Decoder::sayClockDisagreement() {
  if (clock_disagreements_ == 0) return;
  std::ostringstream s;
  s << src_ << ": " << clock_disagreements_
    << " ensembles whose Y2K clock and pre-Y2K real-time clock disagree by more than "
    << kClockAgreementS << " s (first #" << first_disagreement_ << ": " << first_clocks_
    << "); the Y2K clock is used";
  rep_.warnings.push_back(s.str());
}

bool Decoder::decodeVariable(const Block& var, std::size_t p, Pd0Ensemble* e) {
  using V = pd0::VariableLeader;
  const std::uint8_t* v = d_ + p + var.off;
  const std::size_t vlen = var.len;
  if (vlen < V::kMinBytes) {
    std::ostringstream s;
    s << at(p) << "variable leader has " << vlen << " bytes, needs at least " << V::kMinBytes
      << "; ensemble skipped";
    warn(s.str());
    return false;
  }
  e->number = u16(v + V::kNumber) | (static_cast<std::uint32_t>(v[V::kNumberMsb]) << 16);
  e->time = decodeClock(v, vlen, p);
  e->bit_result = u16(v + V::kBitResult);
  e->sound_speed_m_s = u16(v + V::kSoundSpeed);
  e->depth_m = u16(v + V::kDepth) * V::kDmToM;
  e->heading_deg = u16(v + V::kHeading) * V::kCentiDegToDeg;
  e->pitch_deg = s16(v + V::kPitch) * V::kCentiDegToDeg;
  e->roll_deg = s16(v + V::kRoll) * V::kCentiDegToDeg;
  e->salinity_ppt = u16(v + V::kSalinity);
  e->temperature_c = s16(v + V::kTemperature) * V::kCentiDegToDeg;
  e->heading_std_deg = v[V::kHeadingStd];
  e->pitch_std_deg = v[V::kPitchStd] * V::kDeciDegToDeg;
  e->roll_std_deg = v[V::kRollStd] * V::kDeciDegToDeg;
  e->error_status = vlen >= V::kBytesWithErrorStatus ? u32(v + V::kErrorStatus) : 0;
  if (vlen >= V::kBytesWithPressure) {
    // RDI documents an unsigned count of decapascals, but instruments record
    // small negative offsets near the surface as two's complement: signed.
    e->pressure_dbar = static_cast<std::int32_t>(u32(v + V::kPressure)) * V::kDaPaToDbar;
    e->pressure_variance_dbar =
        static_cast<std::int32_t>(u32(v + V::kPressureVariance)) * V::kDaPaToDbar;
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
  return true;
}

void Decoder::decodeBottomTrack(const Block& b, std::size_t p, Pd0Ensemble* e) {
  using B = pd0::BottomTrack;
  if (b.len < B::kMinBytes) {
    std::ostringstream s;
    s << at(p) << "bottom-track block has " << b.len << " bytes, needs " << B::kMinBytes
      << "; block ignored";
    warn(s.str());
    return;
  }
  const std::uint8_t* t = d_ + p + b.off;
  for (int k = 0; k < 4; ++k) {
    double range_cm = u16(t + B::kRange + 2 * k);
    if (b.len >= B::kBytesWithRangeMsb) range_cm += 65536.0 * t[B::kRangeMsb + k];
    e->bt_range_m[k] = range_cm * B::kCmToM;
    const std::int16_t raw = s16(t + B::kVelocity + 2 * k);
    e->bt_velocity_mm_s[k] = raw == pd0::kBadVelocity ? kNaN : static_cast<double>(raw);
    e->bt_correlation[k] = t[B::kCorrelation + k];
    e->bt_amplitude[k] = t[B::kAmplitude + k];
    e->bt_percent_good[k] = t[B::kPercentGood + k];
  }
  e->has_bottom_track = true;
}

void Decoder::decodeProfiles(const BlockList& list, std::size_t p, Pd0Ensemble* e) {
  const std::size_t nb = static_cast<std::size_t>(out_.config.beams);
  const std::size_t nc = static_cast<std::size_t>(out_.config.cells);
  const std::size_t ncb = nb * nc;
  // present or not, always sized cells x beams
  e->velocity_mm_s.assign(ncb, std::numeric_limits<float>::quiet_NaN());
  e->correlation.assign(ncb, 0);
  e->echo_intensity.assign(ncb, 0);
  e->percent_good.assign(ncb, 0);
  e->bt_range_m.fill(0.0);
  e->bt_velocity_mm_s.fill(kNaN);
  auto shortBlock = [&](const char* what, std::size_t have, std::size_t need) {
    std::ostringstream s;
    s << at(p) << what << " block has " << have << " bytes, needs " << need << " for " << nc
      << " cells x " << nb << " beams; block ignored";
    warn(s.str());
  };
  for (std::size_t i = 0; i < list.count; ++i) {
    const Block& b = list.blocks[i];
    const std::uint8_t* q = d_ + p + b.off + pd0::Profile::kData;
    switch (b.id) {
      case pd0::kVelocityId: {
        const std::size_t need = pd0::Profile::velocityBytes(ncb);
        if (b.len < need) {
          shortBlock("velocity", b.len, need);
          break;
        }
        for (std::size_t k = 0; k < ncb; ++k) {
          const std::int16_t raw = s16(q + 2 * k);
          e->velocity_mm_s[k] = raw == pd0::kBadVelocity
                                    ? std::numeric_limits<float>::quiet_NaN()
                                    : static_cast<float>(raw);
        }
        e->has_velocity = true;
        break;
      }
      case pd0::kCorrelationId:
      case pd0::kEchoIntensityId:
      case pd0::kPercentGoodId: {
        const char* what = b.id == pd0::kCorrelationId     ? "correlation"
                           : b.id == pd0::kEchoIntensityId ? "echo intensity"
                                                           : "percent good";
        const std::size_t need = pd0::Profile::byteBlockBytes(ncb);
        if (b.len < need) {
          shortBlock(what, b.len, need);
          break;
        }
        std::vector<std::uint8_t>& dst = b.id == pd0::kCorrelationId ? e->correlation
                                         : b.id == pd0::kEchoIntensityId
                                             ? e->echo_intensity
                                             : e->percent_good;
        std::copy(q, q + ncb, dst.begin());
        if (b.id == pd0::kCorrelationId) e->has_correlation = true;
        break;
      }
      case pd0::kBottomTrackId:
        decodeBottomTrack(b, p, e);
        break;
      default:
        break;
    }
  }
}

bool Decoder::decodeEnsemble(std::size_t p, std::size_t nbytes, Pd0Ensemble* e) {
  BlockList list;
  if (!locateBlocks(p, nbytes, &list)) return false;
  Pd0Config cfg;
  if (!decodeFixed(d_ + p + list.fixed->off, list.fixed->len, p, &cfg)) return false;
  if (!acceptConfig(p, cfg)) return false;
  e->byte_offset = p;
  e->looks_up = cfg.looks_up;
  if (!decodeVariable(*list.variable, p, e)) return false;
  decodeProfiles(list, p, e);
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
    while (first + 1 < size && !(data[first] == pd0::Header::kIdByte && data[first + 1] == pd0::Header::kIdByte)) ++first;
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

namespace {

/// The file's bytes, read whole (in the string the bounded reader returns).
std::string pd0FileBytes(const std::string& path, std::size_t max_bytes) {
  std::string bytes;
  try {
    bytes = readBoundedFile(path, max_bytes, "a 6-hour cast at one ping a second is about 20 MB");
  } catch (const BoundedReadError& e) {
    throw Pd0Error(path, 0, e.what());
  }
  if (bytes.empty()) throw Pd0Error(path, 0, "file is empty, no PD0 data");
  return bytes;
}

}  // namespace

std::vector<std::uint8_t> readPd0Bytes(const std::string& path, std::size_t max_bytes) {
  const std::string bytes = pd0FileBytes(path, max_bytes);
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

Pd0File readPd0File(const std::string& path, std::size_t max_bytes) {
  const std::string bytes = pd0FileBytes(path, max_bytes);
  return decodePd0(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), path);
}

}  // namespace compasscal
