#include "hal/socketcan/board_joints.hpp"

#include <cstdio>
#include <numbers>

namespace vgfc::hal {

bool canOpenConfigFromBoard(const hal::BoardConfig& board, CanOpenConfig* out, std::string* error) {
  const hal::JointBusConfig& jb = board.joints;
  CanOpenConfig cc;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    cc.node_ids[i] = static_cast<std::uint8_t>(jb.node_ids[i]);
    cc.scales[i] = CountScale{jb.counts_per_rev[i] / (2.0 * std::numbers::pi), jb.zero_counts[i]};
    if (!validScale(cc.scales[i])) {
      *error = "board file: joints.counts_per_rev: joint " + std::to_string(j + 1) + " does not fit 32-bit counts";
      return false;
    }
  }
  cc.convention.coupling = jb.j23_coupling;
  cc.cycle_us = 1'000'000 / board.rate_hz;
  cc.heartbeat_producer_ms = jb.heartbeat_ms;
  cc.heartbeat_timeout_ms = jb.heartbeat_timeout_ms;
  cc.feedback_timeout_cycles = jb.feedback_timeout_cycles;
  cc.sdo_timeout_ms = jb.sdo_timeout_ms;
  cc.master_node_id = static_cast<std::uint8_t>(jb.master_node_id);
  cc.master_heartbeat_ms = jb.master_heartbeat_ms;
  cc.master_timeout_ms = jb.master_heartbeat_timeout_ms > 0 ? jb.master_heartbeat_timeout_ms
                                                            : defaultMasterTimeoutMs(jb.master_heartbeat_ms, cc.cycle_us);
  cc.abort_option = static_cast<std::int16_t>(jb.abort_connection_option);
  cc.quick_stop_option = static_cast<std::int16_t>(jb.quick_stop_option);
  cc.quick_stop_decel_rad_s2 = jb.quick_stop_decel_rad_s2;
  cc.mode_timeout_ms = jb.mode_timeout_ms;
  *out = cc;
  return true;
}

int canFrameBits(int bytes) {
  // SOF, identifier, RTR, IDE, r0, DLC, data, CRC: 34 + 8n bits exposed to stuffing (one stuff
  // bit per 4 at worst after the first); CRC delimiter, ACK, EOF: 10; interframe space: 3.
  const int stuffed = 34 + 8 * bytes;
  return stuffed + (stuffed - 1) / 4 + 10 + 3;
}

int canCycleBits() { return 6 * canFrameBits(6) + canFrameBits(0) + canFrameBits(1) + 12 * canFrameBits(6); }

bool canCycleFits(const hal::BoardConfig& board, std::string* error) {
  const double bits = canCycleBits();
  const double period_bits = static_cast<double>(board.joints.bitrate) / board.rate_hz;
  if (bits <= kMaxCanCycleLoad * period_bits) return true;
  const int max_rate = static_cast<int>(kMaxCanCycleLoad * board.joints.bitrate / bits);
  char text[320];
  std::snprintf(text, sizeof text,
                "board file: rate_hz %d with joints.bitrate %d: one CANopen cycle (%d frames, %.0f bit times, %.2f ms) "
                "takes %.0f %% of the %.2f ms period, more than %.0f %%: at most rate_hz %d at this bit rate, or a bus "
                "of at least %.0f bit/s for this rate",
                board.rate_hz, board.joints.bitrate, 20, bits, bits / board.joints.bitrate * 1e3,
                100.0 * bits / period_bits, 1e3 / board.rate_hz, 100.0 * kMaxCanCycleLoad, max_rate,
                bits * board.rate_hz / kMaxCanCycleLoad);
  *error = text;
  return false;
}

}  // namespace vgfc::hal
