// compasscal: the byte layout of an RDI PD0 ensemble, written once for the
// decoder (pd0_reader.cpp), the encoder (pd0_writer.cpp) and the in-place
// heading patch (pd0_heading_patch.cpp).
//
// After RDI's "WorkHorse Commands and Output Data Format" (section 5).  All
// multi-byte fields are little-endian.  Offsets are bytes from the start of
// their block (the block's 2-byte id included), the header's from the
// ensemble start.  Scale factors convert the recorded integer to the unit in
// the constant's name.
#pragma once

#include <cstddef>
#include <cstdint>

namespace compasscal {
namespace pd0 {

// ---- little-endian field access
inline std::uint16_t u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::int16_t s16(const std::uint8_t* p) { return static_cast<std::int16_t>(u16(p)); }
inline std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline void put16(std::uint8_t* p, unsigned v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
}
inline void put32(std::uint8_t* p, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<std::uint8_t>((v >> (8 * k)) & 0xFF);
}
/// PD0 checksum: the sum of the n bytes modulo 65536.
inline unsigned checksum(const std::uint8_t* p, std::size_t n) {
  unsigned sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += p[i];
  return sum & 0xFFFFu;
}

/// RDI's bad-velocity marker.
constexpr std::int16_t kBadVelocity = -32768;

// ---- data-type ids
constexpr std::uint16_t kFixedLeaderId = 0x0000;
constexpr std::uint16_t kVariableLeaderId = 0x0080;
constexpr std::uint16_t kVelocityId = 0x0100;
constexpr std::uint16_t kCorrelationId = 0x0200;
constexpr std::uint16_t kEchoIntensityId = 0x0300;
constexpr std::uint16_t kPercentGoodId = 0x0400;
constexpr std::uint16_t kBottomTrackId = 0x0600;

// ---- header (from the ensemble start)
struct Header {
  static constexpr std::uint8_t kIdByte = 0x7F;  ///< bytes 0 and 1
  static constexpr std::size_t kByteCount = 2;   ///< u16: bytes to the checksum
  static constexpr std::size_t kSpare = 4;
  static constexpr std::size_t kDataTypes = 5;   ///< u8: number of data types
  static constexpr std::size_t kOffsets = 6;     ///< u16 per data type
  static constexpr std::size_t kMinBytes = 6;    ///< through the data-type count
  static constexpr std::size_t kMaxDataTypes = 64;
  /// Bytes of the header with n data types.
  static constexpr std::size_t bytes(std::size_t n) { return kOffsets + 2 * n; }
};

// ---- fixed leader (id 0x0000)
struct FixedLeader {
  static constexpr std::size_t kFirmwareVersion = 2;   ///< u8
  static constexpr std::size_t kFirmwareRevision = 3;  ///< u8
  static constexpr std::size_t kSystemConfig = 4;      ///< u16 (LSB, MSB)
  static constexpr std::size_t kRealSimFlag = 6;       ///< u8, 0 = real data
  static constexpr std::size_t kLagLength = 7;
  static constexpr std::size_t kBeams = 8;
  static constexpr std::size_t kCells = 9;
  static constexpr std::size_t kPingsPerEnsemble = 10;  ///< u16
  static constexpr std::size_t kCellSize = 12;          ///< u16, cm
  static constexpr std::size_t kBlank = 14;             ///< u16, cm
  static constexpr std::size_t kProfilingMode = 16;
  static constexpr std::size_t kLowCorrThreshold = 17;
  static constexpr std::size_t kCodeRepetitions = 18;
  static constexpr std::size_t kPercentGoodMin = 19;
  static constexpr std::size_t kErrorVelocityMax = 20;  ///< u16, mm/s
  static constexpr std::size_t kCoordTransform = 25;    ///< EX bits
  static constexpr std::size_t kHeadingAlignment = 26;  ///< s16, 0.01 deg
  static constexpr std::size_t kHeadingBias = 28;       ///< s16, 0.01 deg
  static constexpr std::size_t kSensorSource = 30;
  static constexpr std::size_t kSensorsAvailable = 31;
  static constexpr std::size_t kBin1Distance = 32;      ///< u16, cm
  static constexpr std::size_t kTransmitPulse = 34;     ///< u16, cm
  static constexpr std::size_t kRefLayerStart = 36;
  static constexpr std::size_t kRefLayerEnd = 37;
  static constexpr std::size_t kFalseTarget = 38;
  static constexpr std::size_t kTransmitLag = 40;       ///< u16, cm
  static constexpr std::size_t kBandwidth = 50;         ///< u16
  static constexpr std::size_t kSystemPower = 52;
  static constexpr std::size_t kSerialNumber = 54;      ///< u32
  static constexpr std::size_t kBeamAngle = 58;         ///< u8, deg
  static constexpr std::size_t kMinBytes = 42;          ///< through transmit lag
  static constexpr std::size_t kBytesWithPower = 53;    ///< through system power
  static constexpr std::size_t kBytesWithSerial = 58;   ///< through serial number
  static constexpr std::size_t kBytes = 59;             ///< through beam angle
  static constexpr double kCmToM = 0.01;
  static constexpr double kMmSToMS = 0.001;
  static constexpr double kCentiDegToDeg = 0.01;
};

// ---- variable leader (id 0x0080)
struct VariableLeader {
  static constexpr std::size_t kNumber = 2;        ///< u16, low 16 bits
  static constexpr std::size_t kRtc = 4;           ///< 7 x u8: yy mm dd hh mm ss hund
  static constexpr std::size_t kNumberMsb = 11;    ///< u8, bits 16..23
  static constexpr std::size_t kBitResult = 12;    ///< u16
  static constexpr std::size_t kSoundSpeed = 14;   ///< u16, m/s
  static constexpr std::size_t kDepth = 16;        ///< u16, dm
  static constexpr std::size_t kHeading = 18;      ///< u16, 0.01 deg
  static constexpr std::size_t kPitch = 20;        ///< s16, 0.01 deg
  static constexpr std::size_t kRoll = 22;         ///< s16, 0.01 deg
  static constexpr std::size_t kSalinity = 24;     ///< u16, ppt
  static constexpr std::size_t kTemperature = 26;  ///< s16, 0.01 C
  static constexpr std::size_t kHeadingStd = 31;   ///< u8, deg
  static constexpr std::size_t kPitchStd = 32;     ///< u8, 0.1 deg
  static constexpr std::size_t kRollStd = 33;      ///< u8, 0.1 deg
  static constexpr std::size_t kAdc = 34;          ///< 8 x u8
  static constexpr std::size_t kErrorStatus = 42;  ///< u32
  static constexpr std::size_t kPressure = 48;     ///< s32 (see reader), daPa
  static constexpr std::size_t kPressureVariance = 52;  ///< s32, daPa
  static constexpr std::size_t kRtcY2k = 57;       ///< 8 x u8: cc yy mm dd hh mm ss hund
  static constexpr std::size_t kMinBytes = 34;     ///< through roll std
  static constexpr std::size_t kBytesWithErrorStatus = 46;
  static constexpr std::size_t kBytesWithPressure = 56;
  static constexpr std::size_t kBytes = 65;        ///< through the Y2K clock
  static constexpr double kDmToM = 0.1;
  static constexpr double kCentiDegToDeg = 0.01;
  static constexpr double kDeciDegToDeg = 0.1;
  static constexpr double kDaPaToDbar = 0.001;
};

// ---- profile blocks (velocity, correlation, echo, percent good)
struct Profile {
  static constexpr std::size_t kData = 2;  ///< values follow the id, cell-major
  /// Bytes of a velocity block (s16 per cell and beam).
  static constexpr std::size_t velocityBytes(std::size_t cells_x_beams) {
    return kData + 2 * cells_x_beams;
  }
  /// Bytes of a correlation / echo / percent-good block (u8 per cell and beam).
  static constexpr std::size_t byteBlockBytes(std::size_t cells_x_beams) {
    return kData + cells_x_beams;
  }
};

// ---- bottom track (id 0x0600); four beams
struct BottomTrack {
  static constexpr std::size_t kPingsPerEnsemble = 2;  ///< u16
  static constexpr std::size_t kDelay = 4;             ///< u16
  static constexpr std::size_t kCorrMin = 6;
  static constexpr std::size_t kAmplitudeMin = 7;
  static constexpr std::size_t kPercentGoodMin = 8;
  static constexpr std::size_t kMode = 9;
  static constexpr std::size_t kErrorVelocityMax = 10;  ///< u16, mm/s
  static constexpr std::size_t kRange = 16;             ///< 4 x u16, cm (low 16 bits)
  static constexpr std::size_t kVelocity = 24;          ///< 4 x s16, mm/s
  static constexpr std::size_t kCorrelation = 32;       ///< 4 x u8
  static constexpr std::size_t kAmplitude = 36;         ///< 4 x u8
  static constexpr std::size_t kPercentGood = 40;       ///< 4 x u8
  static constexpr std::size_t kRefLayerMin = 44;       ///< u16, dm
  static constexpr std::size_t kRefLayerNear = 46;      ///< u16, dm
  static constexpr std::size_t kRefLayerFar = 48;       ///< u16, dm
  static constexpr std::size_t kRefLayerVelocity = 50;  ///< 4 x s16
  static constexpr std::size_t kMaxDepth = 70;          ///< u16, dm
  static constexpr std::size_t kRangeMsb = 77;          ///< 4 x u8, range bits 16..23
  static constexpr std::size_t kMinBytes = 44;          ///< through percent good
  static constexpr std::size_t kBytesWithRangeMsb = 81;
  static constexpr std::size_t kBytes = 87;             ///< as the writer emits it
  static constexpr double kCmToM = 0.01;
};

}  // namespace pd0
}  // namespace compasscal
