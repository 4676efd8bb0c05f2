// CANopen framing, the CiA 402 state decoding and the drive count conversion, against bytes
// and values worked out by hand from CiA 301 / CiA 402.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "hal/socketcan/board_joints.hpp"
#include "hal/socketcan/canopen.hpp"
#include "hal/socketcan/cia402.hpp"
#include "hal/socketcan/drive_counts.hpp"
#include "support/random.hpp"

namespace vgfc {
namespace {

using namespace canopen;
using hal::CanFrame;

void expectBytes(const CanFrame& f, std::uint32_t id, std::initializer_list<int> bytes) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.len, bytes.size());
  int i = 0;
  for (int b : bytes) EXPECT_EQ(f.data[i++], b) << "byte " << i - 1;
}

TEST(CanOpenFrames, NmtSyncHeartbeat) {
  expectBytes(nmtFrame(NmtCommand::kStart, 0), 0x000, {0x01, 0x00});
  expectBytes(nmtFrame(NmtCommand::kResetCommunication, 5), 0x000, {0x82, 0x05});
  expectBytes(syncFrame(), 0x080, {});
  expectBytes(heartbeatFrame(3, NmtState::kOperational), 0x703, {0x05});
  expectBytes(heartbeatFrame(3, NmtState::kPreOperational), 0x703, {0x7F});
}

TEST(CanOpenFrames, SdoExpeditedDownloadBytes) {
  // Write 0x6060:00 = 8 (one byte): command 0x2F, index little-endian.
  expectBytes(sdoDownload(2, 0x6060, 0, 8, 1), 0x602, {0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0});
  // Write 0x1017:00 = 20 ms (two bytes): 0x2B.
  expectBytes(sdoDownload(1, 0x1017, 0, 20, 2), 0x601, {0x2B, 0x17, 0x10, 0x00, 20, 0, 0, 0});
  // Write 0x1600:01 = 0x60400010 (four bytes): 0x23.
  expectBytes(sdoDownload(6, 0x1600, 1, 0x60400010, 4), 0x606, {0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60});
  // Upload request and replies.
  expectBytes(sdoUploadRequest(4, 0x6061, 0), 0x604, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0});
  expectBytes(sdoDownloadAck(4, 0x6060, 0), 0x584, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0});
  expectBytes(sdoUploadReply(4, 0x6061, 0, 8, 1), 0x584, {0x4F, 0x61, 0x60, 0x00, 8, 0, 0, 0});
  expectBytes(sdoAbort(4, 0x1600, 1, kAbortCannotMap, true), 0x584, {0x80, 0x00, 0x16, 0x01, 0x41, 0x00, 0x04, 0x06});
}

TEST(CanOpenFrames, SdoParseRoundTrip) {
  for (int size = 1; size <= 4; ++size) {
    const std::uint32_t v = 0xA1B2C3D4u;
    const SdoMessage m = parseSdo(sdoDownload(9, 0x2000, 3, v, size), false);
    EXPECT_EQ(m.kind, SdoMessage::kDownload);
    EXPECT_EQ(m.index, 0x2000);
    EXPECT_EQ(m.sub, 3);
    EXPECT_EQ(m.size_bytes, size);
    EXPECT_EQ(m.value, size == 4 ? v : v & ((1u << (8 * size)) - 1));
    const SdoMessage r = parseSdo(sdoUploadReply(9, 0x2000, 3, v, size), true);
    EXPECT_EQ(r.kind, SdoMessage::kUploadReply);
    EXPECT_EQ(r.value, m.value);
  }
  EXPECT_EQ(parseSdo(sdoAbort(1, 0x6060, 0, kAbortRange, true), true).kind, SdoMessage::kAbort);
  EXPECT_EQ(parseSdo(sdoAbort(1, 0x6060, 0, kAbortRange, true), true).value, kAbortRange);
  EXPECT_EQ(parseSdo(sdoDownloadAck(1, 0x6060, 0), true).kind, SdoMessage::kDownloadAck);
  CanFrame short_frame = sdoDownloadAck(1, 0x6060, 0);
  short_frame.len = 4;
  EXPECT_EQ(parseSdo(short_frame, true).kind, SdoMessage::kInvalid);
}

TEST(CanOpenFrames, EmcyAndPdos) {
  const CanFrame e = emcyFrame(3, {0x8611, 0x81});
  expectBytes(e, 0x083, {0x11, 0x86, 0x81, 0, 0, 0, 0, 0});
  Emcy back;
  ASSERT_TRUE(parseEmcy(e, &back));
  EXPECT_EQ(back.code, 0x8611);
  EXPECT_EQ(back.error_register, 0x81);

  // RPDO1: controlword 0x000F, target -2 (0xFFFFFFFE).
  expectBytes(encode(2, Rpdo1{0x000F, -2}), 0x202, {0x0F, 0x00, 0xFE, 0xFF, 0xFF, 0xFF});
  // TPDO1: statusword 0x1237, position 0x01020304.
  expectBytes(encode(2, Tpdo1{0x1237, 0x01020304}), 0x182, {0x37, 0x12, 0x04, 0x03, 0x02, 0x01});
  // TPDO2: velocity -1000, torque -5.
  expectBytes(encode(2, Tpdo2{-1000, -5}), 0x282, {0x18, 0xFC, 0xFF, 0xFF, 0xFB, 0xFF});
  Rpdo1 r;
  ASSERT_TRUE(decode(encode(1, Rpdo1{0x1234, std::numeric_limits<std::int32_t>::min()}), &r));
  EXPECT_EQ(r.controlword, 0x1234);
  EXPECT_EQ(r.target_counts, std::numeric_limits<std::int32_t>::min());
  Tpdo1 t;
  ASSERT_TRUE(decode(encode(1, Tpdo1{0x0627, std::numeric_limits<std::int32_t>::max()}), &t));
  EXPECT_EQ(t.position_counts, std::numeric_limits<std::int32_t>::max());
  Tpdo2 t2;
  CanFrame bad = encode(1, Tpdo2{1, 2});
  bad.len = 5;
  EXPECT_FALSE(decode(bad, &t2));
  EXPECT_EQ(mapEntry(0x607A, 0, 32), 0x607A0020u);
}

// Every command byte of an expedited transfer (CiA 301: ccs/scs bits 7..5, n 3..2, e 1, s 0).
TEST(CanOpenFrames, SdoCommandBytesWithAndWithoutASize) {
  auto reply = [](std::uint8_t cmd, std::uint32_t data) {
    CanFrame f = sdoUploadReply(2, 0x6061, 0, 0, 4);
    f.data[0] = cmd;
    for (int i = 0; i < 4; ++i) f.data[4 + i] = static_cast<std::uint8_t>(data >> (8 * i));
    return parseSdo(f, true);
  };
  EXPECT_EQ(reply(0x4F, 0xFFFFFF08).size_bytes, 1);
  EXPECT_EQ(reply(0x4F, 0xFFFFFF08).value, 0x08u);
  EXPECT_EQ(reply(0x4B, 0xFFFF1234).value, 0x1234u);
  EXPECT_EQ(reply(0x47, 0xFF123456).value, 0x123456u);
  EXPECT_EQ(reply(0x43, 0x12345678).value, 0x12345678u);
  const SdoMessage no_size = reply(0x42, 0xA5A5A508);  // e = 1, s = 0: how many bytes is unsaid
  EXPECT_EQ(no_size.kind, SdoMessage::kUploadReply);
  EXPECT_EQ(no_size.size_bytes, 0);
  EXPECT_EQ(no_size.value, 0xA5A5A508u);
  EXPECT_EQ(sdoValue(no_size, 1), 0x08u);
  EXPECT_EQ(sdoValue(no_size, 2), 0xA508u);
  EXPECT_EQ(sdoValue(no_size, 4), 0xA5A5A508u);
  EXPECT_EQ(sdoValue(reply(0x4B, 0x00001234), 4), 0x1234u);  // a sized reply keeps its size
  EXPECT_EQ(reply(0x41, 0x4).kind, SdoMessage::kInvalid);    // segmented: not used here
  expectBytes(sdoUploadReplyNoSize(2, 0x6061, 0, 0x08), 0x582, {0x42, 0x61, 0x60, 0x00, 0x08, 0, 0, 0});
  // A download request without a size (0x22) is understood by a server.
  CanFrame d = sdoDownload(5, 0x1017, 0, 20, 2);
  d.data[0] = 0x22;
  const SdoMessage dm = parseSdo(d, false);
  EXPECT_EQ(dm.kind, SdoMessage::kDownload);
  EXPECT_EQ(dm.size_bytes, 0);
  EXPECT_EQ(dm.value, 20u);
  // The client's abort on a timeout: 0x600 + n, 0x80, index, sub, 0x05040000.
  expectBytes(sdoAbort(5, 0x6061, 0, kAbortTimeout, false), 0x605, {0x80, 0x61, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05});
  EXPECT_TRUE(abortMeansAbsent(0x06020000));
  EXPECT_TRUE(abortMeansAbsent(0x06090011));
  EXPECT_FALSE(abortMeansAbsent(0x06010002));
}

TEST(CanOpenFrames, ObjectEncodingsTheMasterWrites) {
  // 0x1016 entry: node in bits 23..16, ms in 15..0 (CodeSys example: node 0x7F, 300 ms).
  EXPECT_EQ(consumerHeartbeatEntry(0x7F, 300), 0x007F012Cu);
  EXPECT_EQ(consumerHeartbeatEntry(127, 30), 0x007F001Eu);
  // PDO COB-IDs: bit 31 off, bit 30 no RTR (TPDO only).
  EXPECT_EQ(tpdoCobId(kTpdo1Base, 3, false), 0xC0000183u);
  EXPECT_EQ(tpdoCobId(kTpdo1Base, 3, true), 0x40000183u);
  EXPECT_EQ(tpdoCobId(kTpdo2Base, 6, true), 0x40000286u);
  EXPECT_EQ(rpdoCobId(kRpdo1Base, 3, false), 0x80000203u);
  EXPECT_EQ(rpdoCobId(kRpdo1Base, 3, true), 0x00000203u);
  // 0x60C2: value x 10^index s; exact with the coarsest unit when there is one.
  struct Case {
    std::int64_t us;
    int value, index;
  };
  for (const Case& c : {Case{4000, 4, -3}, Case{1000, 1, -3}, Case{2500, 25, -4}, Case{500, 5, -4},
                        Case{1250, 125, -5}, Case{100, 1, -4}, Case{255, 255, -6}, Case{66666, 67, -3},
                        Case{3333, 33, -4}}) {
    const InterpolationPeriod p = interpolationPeriod(c.us);
    EXPECT_EQ(p.value, c.value) << c.us;
    EXPECT_EQ(p.index, c.index) << c.us;
    EXPECT_TRUE(p.ok) << c.us;
    EXPECT_NEAR(p.relative_error, std::abs(c.value * std::pow(10.0, c.index + 6) - c.us) / c.us, 1e-12) << c.us;
  }
  EXPECT_FALSE(interpolationPeriod(2500, -3).ok);  // 2.5 ms in whole ms: 3 (20 % off)
  EXPECT_TRUE(interpolationPeriod(4000, -4).ok);   // 40 x 10^-4
  EXPECT_EQ(interpolationPeriod(4000, -4).value, 40);
  EXPECT_FALSE(interpolationPeriod(4000, -6).ok);  // 4000 > 255
}

TEST(CanOpenFrames, EmcyClassesFromTheCodeAndTheErrorRegister) {
  EXPECT_EQ(classifyEmcy({0x0000, 0x00}), EmcyClass::kReset);
  EXPECT_EQ(classifyEmcy({0x0000, 0x01}), EmcyClass::kReset);
  EXPECT_EQ(classifyEmcy({0x4210, 0x00}), EmcyClass::kWarning);  // no error present: a warning
  EXPECT_EQ(classifyEmcy({0x4210, 0x09}), EmcyClass::kFault);    // temperature error
  EXPECT_EQ(classifyEmcy({0x8120, 0x11}), EmcyClass::kWarning);  // error passive: information
  EXPECT_EQ(classifyEmcy({0x8130, 0x11}), EmcyClass::kFault);
  EXPECT_EQ(classifyEmcy({0x2310, 0x03}), EmcyClass::kFault);
  EXPECT_EQ(classifyEmcy({0x8611, 0x21}), EmcyClass::kFault);
  EXPECT_EQ(classifyEmcy({0xFF01, 0x81}), EmcyClass::kFault);
}

TEST(Cia402, DecodeEveryStateAndIgnoredBits) {
  using cia402::State;
  struct Case {
    std::uint16_t sw;
    State s;
  };
  const Case cases[] = {
      {0x0000, State::kNotReadyToSwitchOn}, {0x0020, State::kNotReadyToSwitchOn}, {0x0040, State::kSwitchOnDisabled},
      {0x0060, State::kSwitchOnDisabled},   {0x0021, State::kReadyToSwitchOn},    {0x0023, State::kSwitchedOn},
      {0x0027, State::kOperationEnabled},   {0x0007, State::kQuickStopActive},    {0x000F, State::kFaultReactionActive},
      {0x002F, State::kFaultReactionActive}, {0x0008, State::kFault},             {0x0028, State::kFault},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(cia402::decode(c.sw), c.s) << std::hex << c.sw;
    // Bits 4, 7 and 8-15 (voltage, warning, manufacturer/mode bits) never change the state.
    EXPECT_EQ(cia402::decode(static_cast<std::uint16_t>(c.sw | 0xFF90)), c.s) << std::hex << c.sw;
    EXPECT_EQ(cia402::decode(cia402::statusword(c.s)), c.s);
  }
}

TEST(Cia402, ControlwordsWalkToOperationEnabled) {
  using cia402::Goal;
  using cia402::State;
  EXPECT_EQ(cia402::controlwordToward(State::kSwitchOnDisabled, Goal::kOperationEnabled, 0), 0x0006);
  EXPECT_EQ(cia402::controlwordToward(State::kReadyToSwitchOn, Goal::kOperationEnabled, 0x06), 0x0007);
  EXPECT_EQ(cia402::controlwordToward(State::kSwitchedOn, Goal::kOperationEnabled, 0x07), 0x000F);
  EXPECT_EQ(cia402::controlwordToward(State::kOperationEnabled, Goal::kOperationEnabled, 0x0F), 0x000F);
  EXPECT_EQ(cia402::controlwordToward(State::kOperationEnabled, Goal::kQuickStop, 0x0F), 0x0002);
  EXPECT_EQ(cia402::controlwordToward(State::kOperationEnabled, Goal::kDisabled, 0x0F), 0x0000);
  // A fault reset is a rising edge of bit 7.
  EXPECT_EQ(cia402::controlwordToward(State::kFault, Goal::kOperationEnabled, 0x0000), 0x0080);
  EXPECT_EQ(cia402::controlwordToward(State::kFault, Goal::kOperationEnabled, 0x0080), 0x0000);
  EXPECT_EQ(cia402::controlwordToward(State::kFault, Goal::kQuickStop, 0x0000), 0x0000);
}

TEST(DriveCounts, RoundTripIsExactForEveryCount) {
  const hal::CountScale scales[] = {{16777216 / (2 * std::numbers::pi), 0},
                                    {1e5, -123456},
                                    {2.5, std::numeric_limits<std::int32_t>::max()},
                                    {3e8, std::numeric_limits<std::int32_t>::min()}};
  test::Rng rng(7);
  for (const hal::CountScale& s : scales) {
    ASSERT_TRUE(hal::validScale(s));
    std::int32_t edge[] = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max(), 0, -1, 1,
                           s.zero_counts};
    for (std::int32_t c : edge) {
      std::int32_t back = 7;
      ASSERT_EQ(hal::radToCounts(hal::countsToRad(c, s), s, &back), hal::CountStatus::kOk) << c;
      EXPECT_EQ(back, c);
    }
    for (int i = 0; i < 20000; ++i) {
      const auto c = static_cast<std::int32_t>(rng.integer(std::numeric_limits<std::int32_t>::min(),
                                                           std::numeric_limits<std::int32_t>::max()));
      std::int32_t back = 0;
      ASSERT_EQ(hal::radToCounts(hal::countsToRad(c, s), s, &back), hal::CountStatus::kOk);
      ASSERT_EQ(back, c);
      std::int32_t v = 0;
      ASSERT_EQ(hal::radPerSToCounts(hal::countsToRadPerS(c, s), s, &v), hal::CountStatus::kOk);
      ASSERT_EQ(v, c);
    }
  }
}

TEST(DriveCounts, HandValuesRoundingAndSaturation) {
  const hal::CountScale s{1000.0, 500};
  std::int32_t c = 0;
  EXPECT_EQ(hal::radToCounts(1.0, s, &c), hal::CountStatus::kOk);
  EXPECT_EQ(c, 1500);
  EXPECT_EQ(hal::radToCounts(-0.0014, s, &c), hal::CountStatus::kOk);
  EXPECT_EQ(c, 499);  // 500 - 1.4 -> 498.6 -> 499
  EXPECT_EQ(hal::radToCounts(0.0005, s, &c), hal::CountStatus::kOk);
  EXPECT_EQ(c, 501);  // halves round away from zero
  EXPECT_DOUBLE_EQ(hal::countsToRad(1500, s), 1.0);
  // Saturation at the type limits, with the status saying so.
  EXPECT_EQ(hal::radToCounts(3e6, s, &c), hal::CountStatus::kSaturated);
  EXPECT_EQ(c, std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(hal::radToCounts(-3e6, s, &c), hal::CountStatus::kSaturated);
  EXPECT_EQ(c, std::numeric_limits<std::int32_t>::min());
  // The last representable counts are not saturated.
  EXPECT_EQ(hal::radToCounts((2147483647.0 - 500) / 1000.0, s, &c), hal::CountStatus::kOk);
  EXPECT_EQ(c, std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(hal::radPerSToCounts(1e300, s, &c), hal::CountStatus::kSaturated);
  EXPECT_EQ(c, std::numeric_limits<std::int32_t>::max());
  // Not finite: refused, output untouched.
  c = 42;
  EXPECT_EQ(hal::radToCounts(std::nan(""), s, &c), hal::CountStatus::kNotFinite);
  EXPECT_EQ(hal::radToCounts(INFINITY, s, &c), hal::CountStatus::kNotFinite);
  EXPECT_EQ(hal::radPerSToCounts(-INFINITY, s, &c), hal::CountStatus::kNotFinite);
  EXPECT_EQ(c, 42);
  EXPECT_FALSE(hal::validScale({0.0, 0}));
  EXPECT_FALSE(hal::validScale({-1.0, 0}));
  EXPECT_FALSE(hal::validScale({4e8, 0}));  // a turn would not fit 32 bits
  EXPECT_FALSE(hal::validScale({std::nan(""), 0}));
}

// The worst-case frame length against the closed form 55 + 10 n bit times of CAN's
// schedulability analysis (11-bit identifiers), and the cycle of docs/can-protocol.md against
// its bus: 2,190 bit times fit a 4 ms cycle at 1 Mbit/s (55 %), not at 500 kbit/s, and not a
// 1 ms cycle at any classical CAN bit rate; the refusal names the keys and the rate that fits.
TEST(CanBusLoad, FrameAndCycleBitTimes) {
  for (int n = 0; n <= 8; ++n) EXPECT_EQ(hal::canFrameBits(n), 55 + 10 * n) << n << " bytes";
  EXPECT_EQ(hal::canCycleBits(), 6 * 115 + 55 + 65 + 12 * 115);
  hal::BoardConfig b;
  b.joints.bitrate = 1000000;
  std::string err;
  b.rate_hz = 250;
  EXPECT_TRUE(hal::canCycleFits(b, &err)) << err;
  b.rate_hz = 365;
  EXPECT_TRUE(hal::canCycleFits(b, &err)) << err;
  b.rate_hz = 366;
  EXPECT_FALSE(hal::canCycleFits(b, &err));
  b.rate_hz = 1000;
  ASSERT_FALSE(hal::canCycleFits(b, &err));
  EXPECT_NE(err.find("rate_hz 1000 with joints.bitrate 1000000"), std::string::npos) << err;
  EXPECT_NE(err.find("at most rate_hz 365"), std::string::npos) << err;
  EXPECT_NE(err.find("2737500 bit/s"), std::string::npos) << err;
  b.rate_hz = 250;
  b.joints.bitrate = 500000;
  EXPECT_FALSE(hal::canCycleFits(b, &err));
  EXPECT_NE(err.find("at most rate_hz 182"), std::string::npos) << err;
}

}  // namespace
}  // namespace vgfc
