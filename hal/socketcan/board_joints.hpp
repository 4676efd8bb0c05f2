// The CANopen master's configuration from the board file's joints section (docs/hal.md): node ids,
// count scales, the J2/J3 convention, the cycle, heartbeats and timeouts. One translation for
// every board that drives the arm over CANopen (the real cell and the simulated one). Init only.
#pragma once

#include <string>

#include "hal/common/board_config.hpp"
#include "hal/socketcan/canopen_master.hpp"

namespace vgfc::hal {

// False, with the key and what was expected in *error, when a joint's scale does not fit.
bool canOpenConfigFromBoard(const hal::BoardConfig& board, CanOpenConfig* out, std::string* error);

// Bit times of one classical CAN data frame, 11-bit identifier, `bytes` data bytes, with the
// worst case of bit stuffing and the 3-bit interframe space (55 for a SYNC, 115 for a PDO of 6).
int canFrameBits(int bytes);
// Bit times of one cycle of the master and the six drives (docs/can-protocol.md, Bus): 6 RPDO1,
// SYNC, the master's heartbeat, 6 TPDO1, 6 TPDO2.
int canCycleBits();
// The most of a cycle the cyclic frames may take: the rest is for the drives' heartbeats, an
// EMCY, an SDO, and the retransmission of a frame lost to an error.
constexpr double kMaxCanCycleLoad = 0.8;
// False, with the board file's keys, the load and the highest rate that fits in *error, when
// one cycle at joints.bitrate takes more than kMaxCanCycleLoad of the period 1 / rate_hz. A bus
// model, for a real bus only (the simulated cell's in-process bus has no bit time).
bool canCycleFits(const hal::BoardConfig& board, std::string* error);

}  // namespace vgfc::hal
