// A simulated CiA 402 servo drive on the in-process bus, faithful at the protocol level: NMT
// (boot-up, pre-operational, operational), an SDO server over the objects the master
// configures, the fixed PDO mapping (it refuses any other), synchronous PDOs, a heartbeat
// producer, EMCY, and the 402 state machine in cyclic synchronous position mode.
//
// Like a real drive it watches the master: without a SYNC for sync_timeout it reacts as its
// abort connection option code (0x6007) says (3, quick stop, as the master configures it).
//
// On each SYNC, in operation enabled and mode 8, it takes the latest target: by default the
// actual position follows it exactly (an ideal drive); a simulated arm instead reads target()
// and reports its own motion through setActual(). A target jump larger than max_step_counts is
// a following error (EMCY 0x8611, fault), as on a real drive.
//
// Fault injection for tests: a drive fault with an EMCY, an EMCY warning alone, a silent
// heartbeat, or total silence.
#pragma once

#include <cstdint>

#include "hal/socketcan/canopen.hpp"
#include "hal/socketcan/cia402.hpp"
#include "hal/socketcan/inproc_bus.hpp"

namespace vgfc::hal {

class FakeCia402Drive : public CanNode {
 public:
  FakeCia402Drive(std::uint8_t node_id, Clock* clock, std::int32_t initial_counts = 0);

  void onFrame(InprocBus& bus, const CanFrame& frame) override;
  void onTime(InprocBus& bus, TimeNs now_ns) override;

  // The arm side.
  std::int32_t target() const { return target_; }
  std::int32_t actual() const { return actual_; }
  void setActual(std::int32_t position_counts, std::int32_t velocity_counts_s);
  void setFollowTarget(bool follow) { follow_ = follow; }
  void setMaxStep(std::int32_t counts) { max_step_ = counts; }
  void setQuickStopCycles(int cycles) { quick_stop_cycles_ = cycles; }
  void setSyncTimeout(TimeNs timeout_ns) { sync_timeout_ns_ = timeout_ns; }
  std::uint16_t abortOption() const { return abort_option_; }

  // State, for tests.
  std::uint8_t nodeId() const { return node_; }
  canopen::NmtState nmt() const { return nmt_; }
  cia402::State state() const { return state_; }
  std::int8_t mode() const { return mode_; }
  std::uint64_t syncs() const { return syncs_; }
  bool pdoMappingOk() const { return rpdo1_ok() && tpdo1_ok() && tpdo2_ok(); }

  // Fault injection (take effect at the next frame the drive sees).
  void injectFault(std::uint16_t emcy_code);  // fault state + EMCY (cleared by a fault reset)
  void injectEmcy(std::uint16_t emcy_code);   // EMCY only (a warning), state unchanged
  void silenceHeartbeat(bool silent) { hb_silent_ = silent; }
  void silence(bool silent) { silent_ = silent; }  // no frames at all (a dead drive)
  void refuseSdo(std::uint16_t index) { refused_index_ = index; }  // abort any access to it

 private:
  void handleNmt(InprocBus& bus, const CanFrame& f);
  void handleSdo(InprocBus& bus, const CanFrame& f);
  void handleSync(InprocBus& bus);
  void applyControlword(std::uint16_t cw);
  void bootUp(InprocBus& bus);
  void maybeHeartbeat(InprocBus& bus);
  void enterFault(InprocBus& bus, std::uint16_t code);
  void startQuickStop(TimeNs now);
  TimeNs now() const { return clock_ != nullptr ? clock_->now() : 0; }
  std::uint32_t sdoWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
  std::uint32_t sdoRead(std::uint16_t index, std::uint8_t sub, std::uint32_t* value, int* size);
  bool rpdo1_ok() const;
  bool tpdo1_ok() const;
  bool tpdo2_ok() const;

  std::uint8_t node_;
  Clock* clock_;
  canopen::NmtState nmt_ = canopen::NmtState::kUnknown;  // powered, not yet booted
  cia402::State state_ = cia402::State::kNotReadyToSwitchOn;
  std::uint16_t controlword_ = 0;
  std::uint16_t rx_controlword_ = 0;  // latest RPDO, applied on SYNC
  std::int32_t rx_target_ = 0;
  bool rx_pending_ = false;
  std::int32_t target_ = 0;
  std::int32_t actual_ = 0;
  std::int32_t velocity_ = 0;
  std::int8_t mode_ = 0;
  std::uint16_t heartbeat_ms_ = 0;
  TimeNs last_heartbeat_ = 0;
  std::uint8_t period_value_ = 0;  // 0x60C2
  std::int8_t period_index_ = -3;
  // PDO communication and mapping parameters, as written by the master.
  std::uint32_t rpdo1_cob_ = canopen::kCobIdInvalid, tpdo1_cob_ = canopen::kCobIdInvalid,
                tpdo2_cob_ = canopen::kCobIdInvalid;
  std::uint8_t rpdo1_type_ = 0, tpdo1_type_ = 0, tpdo2_type_ = 0;
  std::uint32_t rpdo1_map_[2] = {}, tpdo1_map_[2] = {}, tpdo2_map_[2] = {};
  std::uint8_t rpdo1_n_ = 0, tpdo1_n_ = 0, tpdo2_n_ = 0;

  bool follow_ = true;
  std::int32_t max_step_ = 1 << 30;
  int quick_stop_cycles_ = 3;
  int quick_stop_left_ = 0;
  TimeNs quick_stop_end_ns_ = 0;
  TimeNs last_sync_ns_ = 0;
  TimeNs sync_timeout_ns_ = 25 * kNsPerMs;
  std::uint16_t abort_option_ = 0;
  bool comm_lost_ = false;
  std::uint16_t refused_index_ = 0;
  std::uint64_t syncs_ = 0;
  std::uint16_t pending_fault_ = 0;
  std::uint16_t pending_emcy_ = 0;
  bool hb_silent_ = false;
  bool silent_ = false;
};

}  // namespace vgfc::hal
