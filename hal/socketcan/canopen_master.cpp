#include "hal/socketcan/canopen_master.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace vgfc::hal {
namespace {

using canopen::NmtState;
using cia402::State;

}  // namespace

int defaultMasterTimeoutMs(int master_heartbeat_ms, int cycle_us) {
  const int tick_ms = (cycle_us + 999) / 1000;
  return 3 * std::max(master_heartbeat_ms, tick_ms);
}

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
  drives_[static_cast<std::size_t>(joint)].sdo_abort = code;
  if (failure_[0] == '\0')
    std::snprintf(failure_, sizeof failure_, "joint %d (node %d): %s", joint + 1,
                  config_.node_ids[static_cast<std::size_t>(joint)], what);
}

CanIo CanOpenJoints::send(const CanFrame& f) {
  const CanIo io = bus_->send(f);
  if (io == CanIo::kWouldBlock) {
    ++refused_this_cycle_;
    ++tx_refused_;
  } else if (io == CanIo::kError) {
    raise(kJointBusError, -1);
  }
  return io;
}

DriveSetup CanOpenJoints::setupFor(int j) const {
  const auto i = static_cast<std::size_t>(j);
  DriveSetup s;
  s.node = config_.node_ids[i];
  s.master_node = config_.master_node_id;
  s.heartbeat_ms = static_cast<std::uint16_t>(config_.heartbeat_producer_ms);
  s.master_timeout_ms = static_cast<std::uint16_t>(config_.master_heartbeat_ms > 0 ? config_.master_timeout_ms : 0);
  s.cycle_us = static_cast<std::uint32_t>(config_.cycle_us);
  s.abort_option = config_.abort_option;
  s.quick_stop_option = config_.quick_stop_option;
  // 0x6085 in the drive's units: counts/s^2 of its own axis.
  const double decel = config_.quick_stop_decel_rad_s2[i] * config_.scales[i].counts_per_rad;
  s.quick_stop_decel = static_cast<std::uint32_t>(std::clamp(std::round(decel), 0.0, 4294967295.0));
  s.sdo_timeout_ns = static_cast<TimeNs>(config_.sdo_timeout_ms) * kNsPerMs;
  s.sdo_retries = config_.sdo_retries;
  s.mode_timeout_ns = static_cast<TimeNs>(config_.mode_timeout_ms) * kNsPerMs;
  return s;
}

void CanOpenJoints::enable() {
  if (faults_.bits != 0) return;  // a latched fault must be reset first
  for (auto& d : drives_) d = DriveStatus{};
  for (auto& c : config_sm_) c.stop();
  have_command_ = false;
  failure_[0] = '\0';
  phase_ = Phase::kBooting;
  goal_ = Goal::kEnable;
  phase_start_ns_ = clock_->now();
  // A bus that is not error active now is reported by the first read.
  bus_state_seen_ = CanBusState::kActive;
  rx_lost_seen_ = bus_->stats().rx_overflows + bus_->stats().rx_queue_drops;
  // NMT reset communication to every node: each answers with its boot-up message.
  send(canopen::nmtFrame(canopen::NmtCommand::kResetCommunication, 0));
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
  const std::uint32_t warnings = faults_.warnings;
  faults_ = JointFaults{};
  faults_.warnings = warnings;  // a count, not a latch
  failure_[0] = '\0';
  reset_requested_ = true;
  reset_cycles_ = kResetCycles;
  goal_ = Goal::kDisable;
  refused_cycles_in_row_ = 0;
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

JointBusStats CanOpenJoints::busStats() const {
  const CanStats& s = bus_->stats();
  JointBusStats b;
  b.state = static_cast<std::uint8_t>(bus_->state());
  b.state_name = toString(bus_->state());
  b.rx_dropped = s.rx_overflows + s.rx_queue_drops;
  b.tx_refused = tx_refused_;
  b.error_frames = s.error_frames;
  return b;
}

void CanOpenJoints::takeEmcy(int j, const canopen::Emcy& e) {
  switch (canopen::classifyEmcy(e)) {
    case canopen::EmcyClass::kReset:
      return;  // the drive's own errors are gone; what latched here stays until resetFaults()
    case canopen::EmcyClass::kWarning:
      ++faults_.warnings;
      faults_.warning_code = e.code;
      faults_.warning_joint = static_cast<std::int8_t>(j);
      return;
    case canopen::EmcyClass::kFault:
      faults_.emcy_code = e.code;
      faults_.emcy_register = e.error_register;
      if (e.code == canopen::kEmcyHeartbeat) {
        // 0x8130 from a drive: its heartbeat consumer fired, it lost the master and reacted
        // (0x6007) on its own. That explains what came with it (its SYNC consumer's EMCY, its
        // state): the words say this first.
        if (!(faults_.bits & kJointControllerLost)) failure_[0] = '\0';
        raise(kJointControllerLost, j);
      } else {
        raise(kJointEmergency, j);
      }
      return;
  }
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
      if (canopen::parseEmcy(f, &e)) takeEmcy(j, e);
      return;
    }
    case canopen::kSdoTxBase: {
      if (phase_ != Phase::kConfiguring) return;
      DriveConfigurator& c = config_sm_[static_cast<std::size_t>(j)];
      const bool producing = c.heartbeatSince() != 0;
      c.onReply(f, clock_->now());
      if (!producing && c.heartbeatSince() != 0) d.last_heartbeat_ns = now;  // the consumer starts now
      if (c.failed()) fail(j, c.failure(), c.abortCode());
      if (c.done()) d.configured = true;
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

// The bus' state and losses. A state is raised when it is entered, not while it lasts, so a
// bus that recovers (passive -> warning -> active) does not fault again after a reset.
void CanOpenJoints::watchBus() {
  const CanBusState bs = bus_->state();
  if (bs != bus_state_seen_) {
    if (bs == CanBusState::kWarning && bus_state_seen_ == CanBusState::kActive) {
      ++faults_.warnings;
      faults_.warning_code = 0;
      faults_.warning_joint = -1;
    }
    if (phase_ != Phase::kIdle) {
      if (bs == CanBusState::kBusOff) raise(kJointBusOff, -1);
      else if (bs == CanBusState::kPassive || bs == CanBusState::kDown) raise(kJointBusError, -1);
    }
    bus_state_seen_ = bs;
  }
  const std::uint64_t lost = bus_->stats().rx_overflows + bus_->stats().rx_queue_drops;
  if (lost != rx_lost_seen_) {
    rx_lost_seen_ = lost;
    if (phase_ != Phase::kIdle) {
      if (failure_[0] == '\0' && !(faults_.bits & kJointBusError))
        std::snprintf(failure_, sizeof failure_, "CAN bus: frames were lost on the way in (%llu so far)",
                      static_cast<unsigned long long>(lost));
      raise(kJointBusError, -1);
    }
  }
}

void CanOpenJoints::read(JointState* state) {
  CanFrame f;
  while (bus_->receive(&f) == CanIo::kOk) takeFrame(f);
  watchBus();

  const TimeNs now = clock_->now();
  const TimeNs hb_timeout = static_cast<TimeNs>(config_.heartbeat_timeout_ms) * kNsPerMs;
  std::uint8_t fresh = 0;
  for (int j = 0; j < kJointCount; ++j) {
    DriveStatus& d = drives_[static_cast<std::size_t>(j)];
    // The heartbeat consumer runs once the drive produces heartbeats.
    const bool hb_configured = d.configured || config_sm_[static_cast<std::size_t>(j)].heartbeatSince() != 0;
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
  }
  advancePhase(now);

  Joints q_drive, qd_drive;
  std::array<bool, kJointCount> stale{};
  for (int j = 0; j < kJointCount; ++j) {
    const DriveStatus& d = drives_[static_cast<std::size_t>(j)];
    q_drive[j] = countsToRad(d.actual_counts, config_.scales[static_cast<std::size_t>(j)]);
    qd_drive[j] = countsToRadPerS(d.velocity_counts_s, config_.scales[static_cast<std::size_t>(j)]);
    // A velocity is a report of one instant: once the drive's TPDO1 is older than the master
    // tolerates (feedback_timeout_cycles, the bound of feedback_lost), or before the first one,
    // it is not known. The angle keeps its last report (where the arm was last seen).
    stale[static_cast<std::size_t>(j)] = !d.feedback_seen || d.cycles_without_feedback > config_.feedback_timeout_cycles;
  }
  state->q_rad = config_.convention.fromDrive(q_drive);
  // The linkage convention is linear, so speeds convert like angles; a stale speed is NaN, and
  // so is joint 3's when the linkage couples it to a stale joint 2.
  state->qd_rad_s = config_.convention.fromDrive(qd_drive);
  constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  for (int j = 0; j < kJointCount; ++j)
    if (stale[static_cast<std::size_t>(j)]) state->qd_rad_s[j] = kUnknown;
  if (stale[1] && config_.convention.coupling != 0.0) state->qd_rad_s[2] = kUnknown;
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
        for (int j = 0; j < kJointCount; ++j) config_sm_[static_cast<std::size_t>(j)].start(setupFor(j), now);
        for (int j = 0; j < kJointCount; ++j) {
          const DriveConfigurator& c = config_sm_[static_cast<std::size_t>(j)];
          if (c.failed()) fail(j, c.failure(), 0);
        }
      } else if (elapsed > static_cast<TimeNs>(config_.boot_timeout_ms) * kNsPerMs) {
        for (int j = 0; j < kJointCount; ++j)
          if (!drives_[static_cast<std::size_t>(j)].booted) fail(j, "no boot-up message after NMT reset", 0);
      }
      break;
    case Phase::kConfiguring:
      if (all([](const DriveStatus& d) { return d.configured; })) {
        send(canopen::nmtFrame(canopen::NmtCommand::kStart, 0));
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
  refused_this_cycle_ = 0;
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
  // The master's heartbeat, on the first cycle at or after its period (CiA 301 0x1017 of the
  // master); the drives' consumers stop them when it stops.
  if (config_.master_heartbeat_ms > 0 && (!heartbeat_started_ || now >= next_heartbeat_ns_)) {
    const TimeNs period = static_cast<TimeNs>(config_.master_heartbeat_ms) * kNsPerMs;
    if (send(canopen::heartbeatFrame(config_.master_node_id, NmtState::kOperational)) == CanIo::kOk)
      ++master_heartbeats_;
    next_heartbeat_ns_ = heartbeat_started_ ? next_heartbeat_ns_ + period : now + period;
    if (next_heartbeat_ns_ <= now) next_heartbeat_ns_ = now + period;
    heartbeat_started_ = true;
  }
  if (phase_ == Phase::kConfiguring) {
    for (int j = 0; j < kJointCount; ++j) {
      DriveConfigurator& c = config_sm_[static_cast<std::size_t>(j)];
      CanFrame f;
      if (!c.step(now, &f)) continue;
      c.sent(send(f) == CanIo::kOk, now);
      if (c.failed()) fail(j, c.failure(), c.abortCode());
    }
  }

  if (phase_ == Phase::kStarting || phase_ == Phase::kEnabling || phase_ == Phase::kRunning) {
    bool any_fault_left = false;
    for (int j = 0; j < kJointCount; ++j) {
      DriveStatus& d = drives_[static_cast<std::size_t>(j)];
      const bool follow = phase_ == Phase::kRunning && goal_ == Goal::kEnable &&
                          d.state == State::kOperationEnabled && have_command_;
      d.target_counts = follow ? command_counts_[static_cast<std::size_t>(j)] : d.actual_counts;
      d.controlword = controlwordFor(j);
      any_fault_left = any_fault_left || d.state == State::kFault;
      send(canopen::encode(config_.node_ids[static_cast<std::size_t>(j)], canopen::Rpdo1{d.controlword, d.target_counts}));
      ++d.cycles_without_feedback;
    }
    if (!any_fault_left) reset_requested_ = false;
    if (reset_cycles_ > 0 && --reset_cycles_ == 0) reset_requested_ = false;  // a fault that stays is real
  }
  if (phase_ != Phase::kIdle) {
    // A SYNC that does not go out is a cycle the drives miss: their SYNC consumers (0x1006)
    // report it within 1.5 periods. Said here, with its cause.
    if (send(canopen::syncFrame()) == CanIo::kWouldBlock && !(faults_.bits & kJointBusError)) {
      if (failure_[0] == '\0')
        std::snprintf(failure_, sizeof failure_,
                      "CAN bus: the transmit queue refused the SYNC (ENOBUFS: raise the interface's txqueuelen)");
      raise(kJointBusError, -1);
    }
    ++cycles_;
  }
  // A frame refused now and then is a late one; refusals cycle after cycle mean the queue
  // cannot carry the cycle (txqueuelen): a bounded burst, then a fault.
  refused_cycles_in_row_ = refused_this_cycle_ > 0 ? refused_cycles_in_row_ + 1 : 0;
  if (refused_cycles_in_row_ > config_.tx_refused_max_cycles && !(faults_.bits & kJointBusError)) {
    if (failure_[0] == '\0')
      std::snprintf(failure_, sizeof failure_,
                    "CAN bus: the transmit queue refused frames %d cycles in a row (ENOBUFS: raise the "
                    "interface's txqueuelen)",
                    refused_cycles_in_row_);
    raise(kJointBusError, -1);
  }
  return ok;
}

}  // namespace vgfc::hal
