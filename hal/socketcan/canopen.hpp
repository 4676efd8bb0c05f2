// CANopen (CiA 301) framing for the joint bus: COB-IDs, NMT, SYNC, heartbeat, EMCY, expedited
// SDO, and the fixed PDO mapping the master and the drives agree on (docs/can-protocol.md).
// Pure functions from values to frames and back; little-endian as CANopen is.
#pragma once

#include <cstdint>

#include "hal/socketcan/can_bus.hpp"

namespace vgfc::canopen {

using hal::CanFrame;

// Function codes (COB-ID = code + node id, except NMT and SYNC).
constexpr std::uint32_t kNmtId = 0x000;
constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint32_t kEmcyBase = 0x080;
constexpr std::uint32_t kTpdo1Base = 0x180;
constexpr std::uint32_t kRpdo1Base = 0x200;
constexpr std::uint32_t kTpdo2Base = 0x280;
constexpr std::uint32_t kSdoTxBase = 0x580;  // server (drive) -> client (master)
constexpr std::uint32_t kSdoRxBase = 0x600;  // client -> server
constexpr std::uint32_t kHeartbeatBase = 0x700;
constexpr std::uint32_t kFunctionMask = 0x780;
constexpr std::uint32_t kNodeMask = 0x07F;

enum class NmtCommand : std::uint8_t {
  kStart = 1,
  kStop = 2,
  kEnterPreOperational = 128,
  kResetNode = 129,
  kResetCommunication = 130,
};

enum class NmtState : std::uint8_t {
  kBootUp = 0,
  kStopped = 4,
  kOperational = 5,
  kPreOperational = 127,
  kUnknown = 255,
};
const char* toString(NmtState s);

CanFrame nmtFrame(NmtCommand command, std::uint8_t node);  // node 0: every node
CanFrame syncFrame();
CanFrame heartbeatFrame(std::uint8_t node, NmtState state);

// SDO (expedited transfers only: every object we use fits in 4 bytes).
CanFrame sdoDownload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                     int size_bytes);
CanFrame sdoUploadRequest(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
CanFrame sdoDownloadAck(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
CanFrame sdoUploadReply(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                        int size_bytes);
CanFrame sdoAbort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t code,
                  bool from_server);

struct SdoMessage {
  enum Kind : std::uint8_t { kDownload, kUploadRequest, kDownloadAck, kUploadReply, kAbort, kInvalid };
  Kind kind = kInvalid;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;  // data (download, upload reply) or abort code
  int size_bytes = 0;       // 1..4 for data
};
// Client request (from_server = false) or server reply (true).
SdoMessage parseSdo(const CanFrame& frame, bool from_server);

// SDO abort codes used here.
constexpr std::uint32_t kAbortTimeout = 0x05040000;
constexpr std::uint32_t kAbortCommand = 0x05040001;
constexpr std::uint32_t kAbortReadOnly = 0x06010002;
constexpr std::uint32_t kAbortNoObject = 0x06020000;
constexpr std::uint32_t kAbortCannotMap = 0x06040041;
constexpr std::uint32_t kAbortRange = 0x06090030;
constexpr std::uint32_t kAbortState = 0x08000022;

struct Emcy {
  std::uint16_t code = 0;  // 0x0000: error reset / no error
  std::uint8_t error_register = 0;
};
CanFrame emcyFrame(std::uint8_t node, const Emcy& emcy);
bool parseEmcy(const CanFrame& frame, Emcy* out);

// The fixed PDO mapping (docs/can-protocol.md):
//   RPDO1 (0x200+n, 6 bytes): controlword 0x6040 u16, target position 0x607A i32
//   TPDO1 (0x180+n, 6 bytes): statusword 0x6041 u16, position actual 0x6064 i32
//   TPDO2 (0x280+n, 6 bytes): velocity actual 0x606C i32, torque actual 0x6077 i16
// All synchronous (transmission type 1): RPDOs take effect and TPDOs are sampled on SYNC.
struct Rpdo1 {
  std::uint16_t controlword = 0;
  std::int32_t target_counts = 0;
};
struct Tpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t position_counts = 0;
};
struct Tpdo2 {
  std::int32_t velocity_counts_s = 0;
  std::int16_t torque_permille = 0;
};
CanFrame encode(std::uint8_t node, const Rpdo1& pdo);
CanFrame encode(std::uint8_t node, const Tpdo1& pdo);
CanFrame encode(std::uint8_t node, const Tpdo2& pdo);
bool decode(const CanFrame& frame, Rpdo1* out);  // checks length only; the caller checks the id
bool decode(const CanFrame& frame, Tpdo1* out);
bool decode(const CanFrame& frame, Tpdo2* out);

// Mapping entries as written to 0x1600/0x1A00/0x1A01: index << 16 | sub << 8 | bits.
constexpr std::uint32_t mapEntry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(sub) << 8 | bits;
}
constexpr std::uint32_t kRpdo1Map[2] = {mapEntry(0x6040, 0, 16), mapEntry(0x607A, 0, 32)};
constexpr std::uint32_t kTpdo1Map[2] = {mapEntry(0x6041, 0, 16), mapEntry(0x6064, 0, 32)};
constexpr std::uint32_t kTpdo2Map[2] = {mapEntry(0x606C, 0, 32), mapEntry(0x6077, 0, 16)};
constexpr std::uint32_t kCobIdInvalid = 0x80000000u;  // bit 31 of a PDO COB-ID: PDO disabled

inline std::uint8_t nodeOf(std::uint32_t id) { return static_cast<std::uint8_t>(id & kNodeMask); }
inline std::uint32_t functionOf(std::uint32_t id) { return id & kFunctionMask; }

}  // namespace vgfc::canopen
