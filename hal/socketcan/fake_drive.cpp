#include "hal/socketcan/fake_drive.hpp"

namespace vgfc::hal {

using canopen::NmtCommand;
using canopen::NmtState;
using cia402::State;

FakeCia402Drive::FakeCia402Drive(std::uint8_t node_id, Clock* clock, std::int32_t initial_counts)
    : node_(node_id), clock_(clock), target_(initial_counts), actual_(initial_counts) {}

void FakeCia402Drive::setActual(std::int32_t position_counts, std::int32_t velocity_counts_s) {
  actual_ = position_counts;
  velocity_ = velocity_counts_s;
}

void FakeCia402Drive::injectFault(std::uint16_t emcy_code) { pending_fault_ = emcy_code; }
void FakeCia402Drive::injectEmcy(std::uint16_t emcy_code) { pending_emcy_ = emcy_code; }

void FakeCia402Drive::onFrame(InprocBus& bus, const CanFrame& f) {
  if (silent_) return;
  if (pending_fault_ != 0) {
    enterFault(bus, pending_fault_);
    pending_fault_ = 0;
  }
  if (pending_emcy_ != 0) {
    bus.transmit(canopen::emcyFrame(node_, {pending_emcy_, 0x01}));
    pending_emcy_ = 0;
  }
  if (f.id == canopen::kNmtId) {
    handleNmt(bus, f);
  } else if (f.id == canopen::kSdoRxBase + node_) {
    handleSdo(bus, f);
  } else if (f.id == canopen::kSyncId) {
    handleSync(bus);
  } else if (f.id == canopen::kRpdo1Base + node_ && nmt_ == NmtState::kOperational &&
             (rpdo1_cob_ & canopen::kCobIdInvalid) == 0) {
    canopen::Rpdo1 pdo;
    if (canopen::decode(f, &pdo)) {
      rx_controlword_ = pdo.controlword;
      rx_target_ = pdo.target_counts;
      rx_pending_ = true;
    }
  }
  maybeHeartbeat(bus);
}

void FakeCia402Drive::bootUp(InprocBus& bus) {
  nmt_ = NmtState::kPreOperational;
  if (state_ == State::kNotReadyToSwitchOn) state_ = State::kSwitchOnDisabled;
  bus.transmit(canopen::heartbeatFrame(node_, NmtState::kBootUp));
  last_heartbeat_ = clock_ != nullptr ? clock_->now() : 0;
}

void FakeCia402Drive::handleNmt(InprocBus& bus, const CanFrame& f) {
  if (f.len != 2 || (f.data[1] != 0 && f.data[1] != node_)) return;
  switch (static_cast<NmtCommand>(f.data[0])) {
    case NmtCommand::kStart:
      if (nmt_ != NmtState::kUnknown) nmt_ = NmtState::kOperational;
      break;
    case NmtCommand::kStop:
      if (nmt_ != NmtState::kUnknown) nmt_ = NmtState::kStopped;
      break;
    case NmtCommand::kEnterPreOperational:
      if (nmt_ != NmtState::kUnknown) nmt_ = NmtState::kPreOperational;
      break;
    case NmtCommand::kResetNode:
      // Application reset: the power stage goes off and the mode is forgotten; then as below.
      state_ = State::kSwitchOnDisabled;
      mode_ = 0;
      abort_option_ = 0;
      [[fallthrough]];
    case NmtCommand::kResetCommunication:
      // The communication objects (0x1000-0x1FFF) return to their defaults: no heartbeat, no PDOs.
      heartbeat_ms_ = 0;
      rpdo1_cob_ = tpdo1_cob_ = tpdo2_cob_ = canopen::kCobIdInvalid;
      rpdo1_n_ = tpdo1_n_ = tpdo2_n_ = 0;
      rpdo1_type_ = tpdo1_type_ = tpdo2_type_ = 0;
      rx_pending_ = false;
      bootUp(bus);
      break;
  }
}

std::uint32_t FakeCia402Drive::sdoWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
  auto pdoCob = [&](std::uint32_t* cob, std::uint32_t base) -> std::uint32_t {
    const std::uint32_t id = v & 0x7FF;
    if (id != base + node_) return canopen::kAbortRange;
    *cob = v & (canopen::kCobIdInvalid | 0x7FF);
    return 0;
  };
  auto mapEntry = [&](std::uint32_t* map, std::uint8_t* n, std::uint32_t cob,
                      const std::uint32_t* allowed) -> std::uint32_t {
    if ((cob & canopen::kCobIdInvalid) == 0) return canopen::kAbortState;  // PDO must be off
    if (sub == 0) {
      if (v > 2) return canopen::kAbortRange;
      for (std::uint32_t i = 0; i < v; ++i)
        if (map[i] != allowed[i]) return canopen::kAbortCannotMap;
      *n = static_cast<std::uint8_t>(v);
      return 0;
    }
    if (sub > 2) return canopen::kAbortNoObject;
    if (*n != 0) return canopen::kAbortState;  // count must be 0 while entries change
    if (v != allowed[sub - 1]) return canopen::kAbortCannotMap;  // fixed mapping only
    map[sub - 1] = v;
    return 0;
  };
  switch (index) {
    case 0x1017:
      if (sub != 0) return canopen::kAbortNoObject;
      heartbeat_ms_ = static_cast<std::uint16_t>(v);
      return 0;
    case 0x6060:
      if (sub != 0) return canopen::kAbortNoObject;
      if (static_cast<std::int8_t>(v) != cia402::kModeCyclicSyncPosition && v != 0)
        return canopen::kAbortRange;
      mode_ = static_cast<std::int8_t>(v);
      return 0;
    case 0x6007:
      if (sub != 0) return canopen::kAbortNoObject;
      if (v > 3) return canopen::kAbortRange;
      abort_option_ = static_cast<std::uint16_t>(v);
      return 0;
    case 0x60C2:
      if (sub == 1) {
        period_value_ = static_cast<std::uint8_t>(v);
        return 0;
      }
      if (sub == 2) {
        period_index_ = static_cast<std::int8_t>(v);
        return 0;
      }
      return canopen::kAbortNoObject;
    case 0x1400:
      if (sub == 1) return pdoCob(&rpdo1_cob_, canopen::kRpdo1Base);
      if (sub == 2) return v == 1 ? (rpdo1_type_ = 1, 0u) : canopen::kAbortRange;
      return canopen::kAbortNoObject;
    case 0x1800:
      if (sub == 1) return pdoCob(&tpdo1_cob_, canopen::kTpdo1Base);
      if (sub == 2) return v == 1 ? (tpdo1_type_ = 1, 0u) : canopen::kAbortRange;
      return canopen::kAbortNoObject;
    case 0x1801:
      if (sub == 1) return pdoCob(&tpdo2_cob_, canopen::kTpdo2Base);
      if (sub == 2) return v == 1 ? (tpdo2_type_ = 1, 0u) : canopen::kAbortRange;
      return canopen::kAbortNoObject;
    case 0x1600: return mapEntry(rpdo1_map_, &rpdo1_n_, rpdo1_cob_, canopen::kRpdo1Map);
    case 0x1A00: return mapEntry(tpdo1_map_, &tpdo1_n_, tpdo1_cob_, canopen::kTpdo1Map);
    case 0x1A01: return mapEntry(tpdo2_map_, &tpdo2_n_, tpdo2_cob_, canopen::kTpdo2Map);
    case 0x1000:
    case 0x6041:
    case 0x6061:
    case 0x6064:
    case 0x606C:
      return canopen::kAbortReadOnly;
    default:
      return canopen::kAbortNoObject;
  }
}

std::uint32_t FakeCia402Drive::sdoRead(std::uint16_t index, std::uint8_t sub, std::uint32_t* v,
                                       int* size) {
  if (sub != 0) return canopen::kAbortNoObject;
  switch (index) {
    case 0x1000: *v = 0x00020192; *size = 4; return 0;  // CiA 402, servo drive
    case 0x1017: *v = heartbeat_ms_; *size = 2; return 0;
    case 0x6041: *v = cia402::statusword(state_); *size = 2; return 0;
    case 0x6060:
    case 0x6061: *v = static_cast<std::uint8_t>(mode_); *size = 1; return 0;
    case 0x6064: *v = static_cast<std::uint32_t>(actual_); *size = 4; return 0;
    case 0x606C: *v = static_cast<std::uint32_t>(velocity_); *size = 4; return 0;
    default: return canopen::kAbortNoObject;
  }
}

void FakeCia402Drive::handleSdo(InprocBus& bus, const CanFrame& f) {
  if (nmt_ != NmtState::kPreOperational && nmt_ != NmtState::kOperational) return;
  const canopen::SdoMessage m = canopen::parseSdo(f, false);
  if (refused_index_ != 0 && m.index == refused_index_) {
    bus.transmit(canopen::sdoAbort(node_, m.index, m.sub, canopen::kAbortNoObject, true));
    return;
  }
  if (m.kind == canopen::SdoMessage::kDownload) {
    const std::uint32_t abort = sdoWrite(m.index, m.sub, m.value);
    bus.transmit(abort == 0 ? canopen::sdoDownloadAck(node_, m.index, m.sub)
                            : canopen::sdoAbort(node_, m.index, m.sub, abort, true));
  } else if (m.kind == canopen::SdoMessage::kUploadRequest) {
    std::uint32_t value = 0;
    int size = 4;
    const std::uint32_t abort = sdoRead(m.index, m.sub, &value, &size);
    bus.transmit(abort == 0 ? canopen::sdoUploadReply(node_, m.index, m.sub, value, size)
                            : canopen::sdoAbort(node_, m.index, m.sub, abort, true));
  } else {
    bus.transmit(canopen::sdoAbort(node_, m.index, m.sub, canopen::kAbortCommand, true));
  }
}

bool FakeCia402Drive::rpdo1_ok() const { return rpdo1_n_ == 2 && rpdo1_type_ == 1; }
bool FakeCia402Drive::tpdo1_ok() const { return tpdo1_n_ == 2 && tpdo1_type_ == 1; }
bool FakeCia402Drive::tpdo2_ok() const { return tpdo2_n_ == 2 && tpdo2_type_ == 1; }

void FakeCia402Drive::enterFault(InprocBus& bus, std::uint16_t code) {
  state_ = State::kFault;
  velocity_ = 0;
  bus.transmit(canopen::emcyFrame(node_, {code, 0x01}));
}

// One transition per SYNC, as the controlword asks (CiA 402 transitions 2-16).
void FakeCia402Drive::applyControlword(std::uint16_t cw) {
  const bool fault_reset_edge = (cw & cia402::kCwFaultReset) && !(controlword_ & cia402::kCwFaultReset);
  controlword_ = cw;
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = (cw & 0x06) == 0x02;
  const std::uint16_t low = cw & 0x8F;
  switch (state_) {
    case State::kFault:
      if (fault_reset_edge) state_ = State::kSwitchOnDisabled;
      break;
    case State::kSwitchOnDisabled:
      if (low == cia402::kCwShutdown) state_ = State::kReadyToSwitchOn;
      break;
    case State::kReadyToSwitchOn:
      if (disable_voltage || quick_stop) state_ = State::kSwitchOnDisabled;
      else if (low == cia402::kCwSwitchOn || low == cia402::kCwEnableOperation) state_ = State::kSwitchedOn;
      break;
    case State::kSwitchedOn:
      if (disable_voltage || quick_stop) state_ = State::kSwitchOnDisabled;
      else if (low == cia402::kCwShutdown) state_ = State::kReadyToSwitchOn;
      else if (low == cia402::kCwEnableOperation) {
        state_ = State::kOperationEnabled;
        target_ = actual_;  // a drive starts from where it is
      }
      break;
    case State::kOperationEnabled:
      if (disable_voltage) state_ = State::kSwitchOnDisabled;
      else if (quick_stop) startQuickStop(now());
      else if (low == cia402::kCwShutdown) state_ = State::kReadyToSwitchOn;
      else if (low == cia402::kCwSwitchOn) state_ = State::kSwitchedOn;
      break;
    case State::kQuickStopActive:
      if (disable_voltage) state_ = State::kSwitchOnDisabled;
      break;
    default:
      break;
  }
}

void FakeCia402Drive::startQuickStop(TimeNs t) {
  state_ = State::kQuickStopActive;
  quick_stop_left_ = quick_stop_cycles_;
  quick_stop_end_ns_ = t + quick_stop_cycles_ * 4 * kNsPerMs;
}

void FakeCia402Drive::onTime(InprocBus& bus, TimeNs now_ns) {
  if (silent_) return;
  maybeHeartbeat(bus);
  if (state_ == State::kQuickStopActive && now_ns >= quick_stop_end_ns_) state_ = State::kSwitchOnDisabled;
  // Communication loss while enabled: no SYNC for too long (a bus-off, a dead master).
  const bool moving = state_ == State::kOperationEnabled;
  if (moving && last_sync_ns_ != 0 && now_ns - last_sync_ns_ > sync_timeout_ns_ && !comm_lost_) {
    comm_lost_ = true;
    switch (abort_option_) {
      case 1: enterFault(bus, 0x8130); break;  // life guard / heartbeat error
      case 2: state_ = State::kSwitchOnDisabled; break;
      case 3: startQuickStop(now_ns); break;
      default: break;
    }
  }
}

void FakeCia402Drive::handleSync(InprocBus& bus) {
  if (nmt_ != NmtState::kOperational) return;
  ++syncs_;
  last_sync_ns_ = now();
  comm_lost_ = false;
  if (state_ == State::kFaultReactionActive) state_ = State::kFault;
  if (state_ == State::kQuickStopActive) {
    velocity_ = 0;  // the ramp itself is the drive's business; it holds at the end
    if (--quick_stop_left_ <= 0) state_ = State::kSwitchOnDisabled;
  }
  if (rx_pending_ && rpdo1_ok()) {
    applyControlword(rx_controlword_);
    if (state_ == State::kOperationEnabled && mode_ == cia402::kModeCyclicSyncPosition) {
      const std::int64_t step = static_cast<std::int64_t>(rx_target_) - target_;
      if (step > max_step_ || step < -static_cast<std::int64_t>(max_step_)) {
        enterFault(bus, 0x8611);  // following error
      } else {
        target_ = rx_target_;
        if (follow_) {
          const double period_s = period_value_ > 0 ? period_value_ * 1e-3 : 0.004;
          velocity_ = static_cast<std::int32_t>(static_cast<double>(target_ - actual_) / period_s);
          actual_ = target_;
        }
      }
    }
    rx_pending_ = false;
  }
  if (state_ != State::kOperationEnabled && follow_) velocity_ = 0;
  if (tpdo1_ok() && (tpdo1_cob_ & canopen::kCobIdInvalid) == 0)
    bus.transmit(canopen::encode(node_, canopen::Tpdo1{cia402::statusword(state_), actual_}));
  if (tpdo2_ok() && (tpdo2_cob_ & canopen::kCobIdInvalid) == 0)
    bus.transmit(canopen::encode(node_, canopen::Tpdo2{velocity_, 0}));
}

void FakeCia402Drive::maybeHeartbeat(InprocBus& bus) {
  if (heartbeat_ms_ == 0 || hb_silent_ || clock_ == nullptr || nmt_ == NmtState::kUnknown) return;
  const TimeNs now = clock_->now();
  if (now - last_heartbeat_ >= static_cast<TimeNs>(heartbeat_ms_) * kNsPerMs) {
    bus.transmit(canopen::heartbeatFrame(node_, nmt_));
    last_heartbeat_ = now;
  }
}

}  // namespace vgfc::hal
