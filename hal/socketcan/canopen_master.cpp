#include "hal/socketcan/canopen_master.hpp"

#include <cstdio>

namespace vgfc::hal {
namespace {

using canopen::NmtState;
using cia402::State;

// One configuration step: an expedited SDO download, or an upload whose value is checked.
struct SdoItem {
  enum Kind : std::uint8_t { kWrite, kCheck };
  enum Value : std::uint8_t { kConst, kPlusNode, kHeartbeatMs, kPeriodMs };
  Kind kind;
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;
  Value value_kind;
  std::uint32_t value;  // the value (kWrite) or the expected value under mask (kCheck)
  std::uint32_t mask;
  const char* what;
};

constexpr std::uint32_t kOff = canopen::kCobIdInvalid;
// The commissioning sequence of docs/can-protocol.md, in order.
constexpr SdoItem kConfigSteps[] = {
    {SdoItem::kCheck, 0x1000, 0, 4, SdoItem::kConst, 402, 0xFFFF, "device type is CiA 402"},
    {SdoItem::kWrite, 0x1017, 0, 2, SdoItem::kHeartbeatMs, 0, 0, "heartbeat producer time"},
    {SdoItem::kWrite, 0x6060, 0, 1, SdoItem::kConst, 8, 0, "mode of operation CSP"},
    {SdoItem::kCheck, 0x6061, 0, 1, SdoItem::kConst, 8, 0xFF, "mode display is CSP"},
    {SdoItem::kWrite, 0x6007, 0, 2, SdoItem::kConst, 3, 0, "abort connection option: quick stop"},
    {SdoItem::kWrite, 0x60C2, 1, 1, SdoItem::kPeriodMs, 0, 0, "interpolation period"},
    {SdoItem::kWrite, 0x60C2, 2, 1, SdoItem::kConst, 0xFD, 0, "interpolation period index -3"},
    {SdoItem::kWrite, 0x1400, 1, 4, SdoItem::kPlusNode, kOff | canopen::kRpdo1Base, 0, "RPDO1 off"},
    {SdoItem::kWrite, 0x1400, 2, 1, SdoItem::kConst, 1, 0, "RPDO1 synchronous"},
    {SdoItem::kWrite, 0x1600, 0, 1, SdoItem::kConst, 0, 0, "RPDO1 mapping cleared"},
    {SdoItem::kWrite, 0x1600, 1, 4, SdoItem::kConst, canopen::kRpdo1Map[0], 0, "RPDO1 controlword"},
    {SdoItem::kWrite, 0x1600, 2, 4, SdoItem::kConst, canopen::kRpdo1Map[1], 0, "RPDO1 target position"},
    {SdoItem::kWrite, 0x1600, 0, 1, SdoItem::kConst, 2, 0, "RPDO1 mapping count"},
    {SdoItem::kWrite, 0x1400, 1, 4, SdoItem::kPlusNode, canopen::kRpdo1Base, 0, "RPDO1 on"},
    {SdoItem::kWrite, 0x1800, 1, 4, SdoItem::kPlusNode, kOff | canopen::kTpdo1Base, 0, "TPDO1 off"},
    {SdoItem::kWrite, 0x1800, 2, 1, SdoItem::kConst, 1, 0, "TPDO1 synchronous"},
    {SdoItem::kWrite, 0x1A00, 0, 1, SdoItem::kConst, 0, 0, "TPDO1 mapping cleared"},
    {SdoItem::kWrite, 0x1A00, 1, 4, SdoItem::kConst, canopen::kTpdo1Map[0], 0, "TPDO1 statusword"},
    {SdoItem::kWrite, 0x1A00, 2, 4, SdoItem::kConst, canopen::kTpdo1Map[1], 0, "TPDO1 position actual"},
    {SdoItem::kWrite, 0x1A00, 0, 1, SdoItem::kConst, 2, 0, "TPDO1 mapping count"},
    {SdoItem::kWrite, 0x1800, 1, 4, SdoItem::kPlusNode, canopen::kTpdo1Base, 0, "TPDO1 on"},
    {SdoItem::kWrite, 0x1801, 1, 4, SdoItem::kPlusNode, kOff | canopen::kTpdo2Base, 0, "TPDO2 off"},
    {SdoItem::kWrite, 0x1801, 2, 1, SdoItem::kConst, 1, 0, "TPDO2 synchronous"},
    {SdoItem::kWrite, 0x1A01, 0, 1, SdoItem::kConst, 0, 0, "TPDO2 mapping cleared"},
    {SdoItem::kWrite, 0x1A01, 1, 4, SdoItem::kConst, canopen::kTpdo2Map[0], 0, "TPDO2 velocity actual"},
    {SdoItem::kWrite, 0x1A01, 2, 4, SdoItem::kConst, canopen::kTpdo2Map[1], 0, "TPDO2 torque actual"},
    {SdoItem::kWrite, 0x1A01, 0, 1, SdoItem::kConst, 2, 0, "TPDO2 mapping count"},
    {SdoItem::kWrite, 0x1801, 1, 4, SdoItem::kPlusNode, canopen::kTpdo2Base, 0, "TPDO2 on"},
};
constexpr int kConfigStepCount = static_cast<int>(sizeof kConfigSteps / sizeof kConfigSteps[0]);

}  // namespace

CanOpenJoints::CanOpenJoints(CanBus* bus, Clock* clock, const CanOpenConfig& config)
    : bus_(bus), clock_(clock), config_(config) {}

void CanOpenJoints::raise(std::uint32_t bits, int joint) {
  const std::uint32_t fresh = bits & ~faults_.bits;
  faults_.bits |= bits;
  if (joint >= 0) faults_.joint_mask = static_cast<std::uint8_t>(faults_.joint_mask | (1u << joint));
  if (fresh == 0 || failure_[0] != '\0' || fresh == kJointConfigFailed) return;
  char names[96];
  describeJointFaults(fresh, names, sizeof names);
  if (joint >= 0)
    std::snprintf(failure_, sizeof failure_, "joint %d (node %d): %s", joint + 1,
                  config_.node_ids[static_cast<std::size_t>(joint)], names);
  else
    std::snprintf(failure_, sizeof failure_, "CAN bus: %s (%s)", names, toString(bus_->state()));
}

void CanOpenJoints::fail(int joint, const char* what, std::uint32_t code) {
  raise(kJointConfigFailed, joint);
  if (failure_[0] == '\0') {
    if (code != 0)
      std::snprintf(failure_, sizeof failure_, "joint %d (node %d): %s (SDO abort 0x%08X)", joint + 1,
                    config_.node_ids[static_cast<std::size_t>(joint)], what, code);
    else
      std::snprintf(failure_, sizeof failure_, "joint %d (node %d): %s", joint + 1,
                    config_.node_ids[static_cast<std::size_t>(joint)], what);
  }
}

void CanOpenJoints::enable() {
  if (faults_.bits != 0) return;  // a latched fault must be reset first
  for (auto& d : drives_) d = DriveStatus{};
  sdo_index_.fill(0);
  sdo_tries_.fill(0);
  sdo_in_flight_.fill(false);
  have_command_ = false;
  failure_[0] = '\0';
  phase_ = Phase::kBooting;
  goal_ = Goal::kEnable;
  phase_start_ns_ = clock_->now();
  // NMT reset communication to every node: each answers with its boot-up message.
  if (bus_->send(canopen::nmtFrame(canopen::NmtCommand::kResetCommunication, 0)) != CanIo::kOk)
    raise(kJointBusError, -1);
}

void CanOpenJoints::quickStop() {
  goal_ = Goal::kQuickStop;
  if (phase_ == Phase::kBooting || phase_ == Phase::kConfiguring) phase_ = Phase::kIdle;
  if (phase_ == Phase::kStarting || phase_ == Phase::kEnabling) phase_ = Phase::kRunning;
}

void CanOpenJoints::disable() {
  goal_ = Goal::kDisable;
  if (phase_ == Phase::kBooting || phase_ == Phase::kConfiguring) phase_ = Phase::kIdle;
  if (phase_ == Phase::kStarting || phase_ == Phase::kEnabling) phase_ = Phase::kRunning;
}

void CanOpenJoints::resetFaults() {
  faults_ = JointFaults{};
  failure_[0] = '\0';
  reset_requested_ = true;
  reset_cycles_ = kResetCycles;
  goal_ = Goal::kDisable;
}

JointPower CanOpenJoints::power() const {
  if (faults_.bits != 0) return JointPower::kFault;
  switch (phase_) {
    case Phase::kIdle: return JointPower::kDisabled;
    case Phase::kBooting:
    case Phase::kConfiguring:
    case Phase::kStarting:
    case Phase::kEnabling: return JointPower::kEnabling;
    case Phase::kRunning: break;
  }
  bool any_moving = false, all_enabled = true, all_off = true;
  for (const auto& d : drives_) {
    const bool on = d.state == State::kOperationEnabled;
    any_moving = any_moving || on || d.state == State::kQuickStopActive;
    all_enabled = all_enabled && on;
    all_off = all_off && (d.state == State::kSwitchOnDisabled || d.state == State::kReadyToSwitchOn ||
                          d.state == State::kNotReadyToSwitchOn);
  }
  switch (goal_) {
    case Goal::kEnable: return all_enabled ? JointPower::kEnabled : JointPower::kEnabling;
    case Goal::kQuickStop: return any_moving ? JointPower::kStopping : JointPower::kStopped;
    case Goal::kDisable:
    case Goal::kHold: return all_off ? JointPower::kDisabled : JointPower::kStopping;
  }
  return JointPower::kFault;
}

void CanOpenJoints::takeFrame(const CanFrame& f) {
  if (f.flags & CanFrame::kExtended) return;
  const std::uint32_t fn = canopen::functionOf(f.id);
  const std::uint8_t node = canopen::nodeOf(f.id);
  int j = -1;
  for (int i = 0; i < kJointCount; ++i)
    if (config_.node_ids[static_cast<std::size_t>(i)] == node) j = i;
  if (j < 0 || f.id == canopen::kSyncId) return;
  DriveStatus& d = drives_[static_cast<std::size_t>(j)];
  const TimeNs now = f.stamp_ns != 0 ? f.stamp_ns : clock_->now();
  switch (fn) {
    case canopen::kHeartbeatBase: {
      if (f.len < 1) return;
      const auto s = static_cast<NmtState>(f.data[0] & 0x7F);
      d.last_heartbeat_ns = now;
      if (s == NmtState::kBootUp) {
        if (phase_ == Phase::kBooting) d.booted = true;
        else if (phase_ != Phase::kIdle) raise(kJointNotOperational, j);  // an unexpected reboot
        d.nmt = NmtState::kPreOperational;
      } else {
        d.nmt = s;
        if (phase_ == Phase::kRunning && s != NmtState::kOperational) raise(kJointNotOperational, j);
      }
      return;
    }
    case canopen::kEmcyBase: {
      canopen::Emcy e;
      if (canopen::parseEmcy(f, &e) && e.code != 0) {
        faults_.emcy_code = e.code;
        faults_.emcy_register = e.error_register;
        raise(kJointEmergency, j);
      }
      return;
    }
    case canopen::kSdoTxBase: {
      if (!sdo_in_flight_[static_cast<std::size_t>(j)] || phase_ != Phase::kConfiguring) return;
      const SdoItem& item = kConfigSteps[sdo_index_[static_cast<std::size_t>(j)]];
      const canopen::SdoMessage m = canopen::parseSdo(f, true);
      if (m.index != item.index || m.sub != item.sub) return;  // a late reply to a retry
      sdo_in_flight_[static_cast<std::size_t>(j)] = false;
      if (m.kind == canopen::SdoMessage::kAbort) {
        d.sdo_abort = m.value;
        fail(j, item.what, m.value);
        return;
      }
      const bool ok = item.kind == SdoItem::kWrite ? m.kind == canopen::SdoMessage::kDownloadAck
                                                   : m.kind == canopen::SdoMessage::kUploadReply &&
                                                         (m.value & item.mask) == item.value;
      if (!ok) {
        fail(j, item.what, 0);
        return;
      }
      if (item.index == 0x1017) d.last_heartbeat_ns = now;  // the consumer starts now
      sdo_tries_[static_cast<std::size_t>(j)] = 0;
      if (++sdo_index_[static_cast<std::size_t>(j)] == kConfigStepCount) d.configured = true;
      return;
    }
    case canopen::kTpdo1Base: {
      canopen::Tpdo1 p;
      if (!canopen::decode(f, &p)) return;
      d.statusword = p.statusword;
      d.state = cia402::decode(p.statusword);
      d.actual_counts = p.position_counts;
      d.last_feedback_ns = now;
      d.feedback_seen = true;
      d.cycles_without_feedback = -1;  // -1: fresh since the last read
      return;
    }
    case canopen::kTpdo2Base: {
      canopen::Tpdo2 p;
      if (canopen::decode(f, &p)) d.velocity_counts_s = p.velocity_counts_s;
      return;
    }
    default:
      return;
  }
}

void CanOpenJoints::read(JointState* state) {
  CanFrame f;
  while (true) {
    const CanIo io = bus_->receive(&f);
    if (io != CanIo::kOk) break;
    takeFrame(f);
  }
  const CanBusState bs = bus_->state();
  if (bs == CanBusState::kBusOff) raise(kJointBusOff, -1);
  else if (bs == CanBusState::kPassive || bs == CanBusState::kDown) raise(kJointBusError, -1);
  if (bus_->stats().rx_overflows != rx_overflows_seen_) {
    rx_overflows_seen_ = bus_->stats().rx_overflows;
    raise(kJointBusError, -1);  // frames were lost
  }

  const TimeNs now = clock_->now();
  const TimeNs hb_timeout = static_cast<TimeNs>(config_.heartbeat_timeout_ms) * kNsPerMs;
  std::uint8_t fresh = 0;
  for (int j = 0; j < kJointCount; ++j) {
    DriveStatus& d = drives_[static_cast<std::size_t>(j)];
    // The heartbeat consumer runs once the drive produces heartbeats.
    const bool hb_configured = d.configured || sdo_index_[static_cast<std::size_t>(j)] > 1;
    if (phase_ != Phase::kIdle && hb_configured && config_.heartbeat_producer_ms > 0 &&
        now - d.last_heartbeat_ns > hb_timeout)
      raise(kJointHeartbeatLost, j);
    if (d.cycles_without_feedback < 0) {
      d.cycles_without_feedback = 0;
      fresh = static_cast<std::uint8_t>(fresh | (1u << j));
    }
    if (phase_ == Phase::kRunning || phase_ == Phase::kEnabling) {
      if (d.cycles_without_feedback > config_.feedback_timeout_cycles) raise(kJointFeedbackLost, j);
      // While a fault reset is under way a drive may still report its old fault.
      if ((d.state == State::kFault || d.state == State::kFaultReactionActive) && reset_cycles_ == 0)
        raise(kJointDriveFault, j);
      if (phase_ == Phase::kRunning && goal_ == Goal::kEnable && d.state != State::kOperationEnabled)
        raise(kJointDriveFault, j);  // a drive dropped out of operation by itself
    }
    // SDO timeouts while configuring.
    if (phase_ == Phase::kConfiguring && sdo_in_flight_[static_cast<std::size_t>(j)] &&
        now - sdo_sent_ns_[static_cast<std::size_t>(j)] > static_cast<TimeNs>(config_.sdo_timeout_ms) * kNsPerMs) {
      sdo_in_flight_[static_cast<std::size_t>(j)] = false;
      if (++sdo_tries_[static_cast<std::size_t>(j)] > config_.sdo_retries)
        fail(j, kConfigSteps[sdo_index_[static_cast<std::size_t>(j)]].what, canopen::kAbortTimeout);
    }
  }
  advancePhase(now);

  Joints q_drive, qd_drive;
  for (int j = 0; j < kJointCount; ++j) {
    const DriveStatus& d = drives_[static_cast<std::size_t>(j)];
    q_drive[j] = countsToRad(d.actual_counts, config_.scales[static_cast<std::size_t>(j)]);
    qd_drive[j] = countsToRadPerS(d.velocity_counts_s, config_.scales[static_cast<std::size_t>(j)]);
  }
  state->q_rad = config_.convention.fromDrive(q_drive);
  // The linkage convention is linear, so speeds convert like angles.
  state->qd_rad_s = config_.convention.fromDrive(qd_drive);
  state->fresh_mask = fresh;
  TimeNs newest = 0;
  for (const auto& d : drives_) newest = d.last_feedback_ns > newest ? d.last_feedback_ns : newest;
  state->stamp_ns = newest;
}

void CanOpenJoints::advancePhase(TimeNs now) {
  if (faults_.bits & kJointConfigFailed) {
    if (phase_ != Phase::kRunning) phase_ = Phase::kIdle;
    return;
  }
  const TimeNs elapsed = now - phase_start_ns_;
  auto all = [&](auto pred) {
    for (const auto& d : drives_)
      if (!pred(d)) return false;
    return true;
  };
  switch (phase_) {
    case Phase::kBooting:
      if (all([](const DriveStatus& d) { return d.booted; })) {
        phase_ = Phase::kConfiguring;
        phase_start_ns_ = now;
      } else if (elapsed > static_cast<TimeNs>(config_.boot_timeout_ms) * kNsPerMs) {
        for (int j = 0; j < kJointCount; ++j)
          if (!drives_[static_cast<std::size_t>(j)].booted) fail(j, "no boot-up message after NMT reset", 0);
      }
      break;
    case Phase::kConfiguring:
      if (all([](const DriveStatus& d) { return d.configured; })) {
        if (bus_->send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0)) != CanIo::kOk) raise(kJointBusError, -1);
        for (auto& d : drives_) d.nmt = NmtState::kOperational;  // confirmed by heartbeats
        phase_ = Phase::kStarting;
        phase_start_ns_ = now;
      }
      break;
    case Phase::kStarting:
      if (all([](const DriveStatus& d) { return d.feedback_seen; })) {
        phase_ = Phase::kEnabling;
      } else if (elapsed > static_cast<TimeNs>(config_.enable_timeout_ms) * kNsPerMs) {
        for (int j = 0; j < kJointCount; ++j)
          if (!drives_[static_cast<std::size_t>(j)].feedback_seen) fail(j, "no TPDO1 after NMT start", 0);
      }
      break;
    case Phase::kEnabling:
      if (all([](const DriveStatus& d) { return d.state == State::kOperationEnabled; })) {
        phase_ = Phase::kRunning;
        have_command_ = false;  // the first target after enabling is where the drives are
      } else if (elapsed > static_cast<TimeNs>(config_.enable_timeout_ms) * kNsPerMs) {
        for (int j = 0; j < kJointCount; ++j) {
          const DriveStatus& d = drives_[static_cast<std::size_t>(j)];
          if (d.state != State::kOperationEnabled) {
            char what[80];
            std::snprintf(what, sizeof what, "did not reach operation enabled (state %s)", cia402::toString(d.state));
            fail(j, what, 0);
          }
        }
      }
      break;
    case Phase::kIdle:
    case Phase::kRunning:
      break;
  }
}

std::uint16_t CanOpenJoints::controlwordFor(int joint) const {
  const DriveStatus& d = drives_[static_cast<std::size_t>(joint)];
  if (d.state == State::kFault) {
    // Reset a drive fault only on request (resetFaults) or while enabling from scratch.
    const bool reset = reset_requested_ || (phase_ == Phase::kEnabling && goal_ == Goal::kEnable);
    return reset ? cia402::controlwordToward(d.state, cia402::Goal::kOperationEnabled, d.controlword)
                 : cia402::kCwDisableVoltage;
  }
  switch (goal_) {
    case Goal::kEnable:
      if (phase_ == Phase::kEnabling || phase_ == Phase::kRunning)
        return cia402::controlwordToward(d.state, cia402::Goal::kOperationEnabled, d.controlword);
      return cia402::kCwDisableVoltage;
    case Goal::kQuickStop: return cia402::controlwordToward(d.state, cia402::Goal::kQuickStop, d.controlword);
    case Goal::kDisable:
    case Goal::kHold: return cia402::kCwDisableVoltage;
  }
  return cia402::kCwDisableVoltage;
}

bool CanOpenJoints::command(const Joints& q_rad) {
  bool ok = q_rad.allFinite();
  if (ok) {
    const Joints q_drive = config_.convention.toDrive(q_rad);
    std::array<std::int32_t, kJointCount> counts{};
    for (int j = 0; j < kJointCount; ++j) {
      if (radToCounts(q_drive[j], config_.scales[static_cast<std::size_t>(j)], &counts[static_cast<std::size_t>(j)]) !=
          CountStatus::kOk) {
        raise(kJointSetpointRange, j);
        ok = false;
      }
    }
    if (ok) {
      command_counts_ = counts;
      have_command_ = true;
    }
  }
  const TimeNs now = clock_->now();
  if (phase_ == Phase::kConfiguring)
    for (int j = 0; j < kJointCount; ++j) sdoStep(j, now);

  if (phase_ == Phase::kStarting || phase_ == Phase::kEnabling || phase_ == Phase::kRunning) {
    bool any_fault_left = false;
    for (int j = 0; j < kJointCount; ++j) {
      DriveStatus& d = drives_[static_cast<std::size_t>(j)];
      const bool follow = phase_ == Phase::kRunning && goal_ == Goal::kEnable &&
                          d.state == State::kOperationEnabled && have_command_;
      d.target_counts = follow ? command_counts_[static_cast<std::size_t>(j)] : d.actual_counts;
      d.controlword = controlwordFor(j);
      any_fault_left = any_fault_left || d.state == State::kFault;
      if (bus_->send(canopen::encode(config_.node_ids[static_cast<std::size_t>(j)],
                                     canopen::Rpdo1{d.controlword, d.target_counts})) == CanIo::kError)
        raise(kJointBusError, -1);
      ++d.cycles_without_feedback;
    }
    if (!any_fault_left) reset_requested_ = false;
    if (reset_cycles_ > 0 && --reset_cycles_ == 0) reset_requested_ = false;  // a fault that stays is real
  }
  if (phase_ != Phase::kIdle) {
    if (bus_->send(canopen::syncFrame()) == CanIo::kError) raise(kJointBusError, -1);
    ++cycles_;
  }
  return ok;
}

void CanOpenJoints::sdoStep(int j, TimeNs now) {
  const auto i = static_cast<std::size_t>(j);
  if (sdo_in_flight_[i] || drives_[i].configured || (faults_.bits & kJointConfigFailed)) return;
  const SdoItem& item = kConfigSteps[sdo_index_[i]];
  const std::uint8_t node = config_.node_ids[i];
  std::uint32_t value = item.value;
  switch (item.value_kind) {
    case SdoItem::kConst: break;
    case SdoItem::kPlusNode: value = item.value + node; break;
    case SdoItem::kHeartbeatMs: value = static_cast<std::uint32_t>(config_.heartbeat_producer_ms); break;
    case SdoItem::kPeriodMs: {
      const int ms = (config_.cycle_us + 500) / 1000;
      value = static_cast<std::uint32_t>(ms < 1 ? 1 : ms > 255 ? 255 : ms);
      break;
    }
  }
  const CanFrame f = item.kind == SdoItem::kWrite ? canopen::sdoDownload(node, item.index, item.sub, value, item.size)
                                                  : canopen::sdoUploadRequest(node, item.index, item.sub);
  if (bus_->send(f) == CanIo::kOk) {
    sdo_in_flight_[i] = true;
    sdo_sent_ns_[i] = now;
  }
}

}  // namespace vgfc::hal
