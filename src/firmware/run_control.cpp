// Run control: the firmware's phases (boot, enabling, ready, running, stopping, stopped) and
// their transitions: the enable timeout, the mission's start, step and end, the stops (a ramp
// at SAFE_STOP_DECEL, the drives' own quick stop, disabling), the supervisor's actions, the
// console's requests and the end of the run. Loop code: no heap, no blocking.
#include "firmware/firmware.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>

namespace vgfc::firmware {

using console::Request;
using console::RequestResult;
using safety::Action;
using safety::FaultKind;

void Firmware::setPhase(Phase p) {
  if (p == phase_) return;
  phase_ = p;
  event("phase %s", toString(p));
}

void Firmware::taskMission() {
  switch (phase_) {
    case Phase::kBoot:
    case Phase::kEnabling: {
      q_cmd_ = joints_.q_rad;  // not followed until enabled: the drives hold where they are
      const hal::JointPower p = hal_.joints->power();
      if (p == hal::JointPower::kEnabled) {
        setPhase(Phase::kReady);
      } else if (p == hal::JointPower::kFault ||
                 t_ns_ - enable_start_ns_ > static_cast<hal::TimeNs>(config_.enable_timeout_s * 1e9)) {
        const char* detail = hal_.joints->detail();
        std::snprintf(stop_reason_, sizeof stop_reason_, "the drives did not enable: %s",
                      detail[0] ? detail : hal::toString(p));
        event("%s", stop_reason_);
        stopUnpowered(Outcome::kDevice);
        return;
      }
      if (phase_ != Phase::kReady) return;
      [[fallthrough]];
    }
    case Phase::kReady:
      q_cmd_ = joints_.q_rad;
      if (!(config_.auto_start || start_requested_)) return;
      start_requested_ = false;
      mission_->start(inputs());
      mission_active_ = true;
      setPhase(Phase::kRunning);
      [[fallthrough]];
    case Phase::kRunning: {
      mission_out_.state = MissionState::kRunning;
      mission_out_.failure[0] = '\0';
      mission_->step(inputs(), &mission_out_);
      q_cmd_ = mission_out_.q_cmd_rad;
      if (mission_out_.state == MissionState::kDone) {
        std::snprintf(stop_reason_, sizeof stop_reason_, "mission %s done", mission_->name());
        event("%s", stop_reason_);
        mission_active_ = false;
        beginStop(StopKind::kRamp, Outcome::kDone);
      } else if (mission_out_.state == MissionState::kFailed) {
        safety::SupervisorInputs in;
        in.now_ns = t_ns_;
        in.tick = tick_;
        supervisor_.report(FaultKind::kMissionFailed, in, 0, 0, -1,
                           mission_out_.failure[0] ? mission_out_.failure : "the mission failed");
      }
      return;
    }
    case Phase::kStopping:
      stopStep();
      return;
    case Phase::kStopped:
      q_cmd_ = joints_.q_rad;
      return;
  }
}

void Firmware::raiseOutcome(Outcome o) {
  if (static_cast<int>(o) > static_cast<int>(outcome_)) outcome_ = o;
}

void Firmware::stopUnpowered(Outcome o) {
  hal_.joints->disable();
  raiseOutcome(o);
  setPhase(Phase::kStopped);
}

void Firmware::beginStop(StopKind kind, Outcome outcome) {
  raiseOutcome(outcome);
  retreating_ = false;
  if (mission_active_) {
    mission_->stop();
    mission_active_ = false;
  }
  stop_kind_ = kind;
  stop_start_ns_ = t_ns_;
  rest_ticks_ = 0;
  stop_velocity_ = have_prev_ ? Joints((q_prev_ - q_prev2_) / period_s_) : Joints(Joints::Zero());
  if (!stop_velocity_.allFinite()) stop_velocity_.setZero();
  setPhase(Phase::kStopping);
}

bool Firmware::beginRetreat(Outcome outcome) {
  if (phase_ != Phase::kRunning || !mission_active_ || !mission_->beginSafeExit(hal::toSeconds(t_ns_ - t0_ns_), stop_reason_))
    return false;
  raiseOutcome(outcome);
  event("%s: the mission brings its tool clear first", stop_reason_);
  stop_kind_ = StopKind::kRamp;
  retreating_ = true;
  stop_start_ns_ = t_ns_;
  setPhase(Phase::kStopping);
  return true;
}

void Firmware::stopStep() {
  const double elapsed_s = hal::toSeconds(t_ns_ - stop_start_ns_);
  switch (stop_kind_) {
    case StopKind::kRamp: {
      if (retreating_) {
        // The mission's own safe exit, its set-points through the supervisor as when it runs.
        mission_out_.state = MissionState::kRunning;
        mission_->step(inputs(), &mission_out_);
        q_cmd_ = mission_out_.q_cmd_rad;
        if (mission_out_.state == MissionState::kRunning && elapsed_s < kRetreatMaxS) return;
        event("%s", mission_out_.state == MissionState::kRunning ? "the mission's safe exit took too long: ramping to rest"
                                                                   : "the mission's tool is clear: ramping to rest");
        retreating_ = false;
        beginStop(StopKind::kRamp, outcome_);  // from this set-point's speed (zero at the end of a retract)
        return;
      }
      // Decelerate the largest joint speed at SAFE_STOP_DECEL and the others in proportion, so
      // the arm stops on the straight joint-space line it was following.
      const double decel = params_->get(stop_decel_param_);
      const double vmax = stop_velocity_.cwiseAbs().maxCoeff();
      if (vmax > 0.0) stop_velocity_ *= std::max(0.0, 1.0 - decel * period_s_ / vmax);
      Joints q = (have_prev_ ? q_prev_ : joints_.q_rad) + stop_velocity_ * period_s_;
      q = q.cwiseMax(config_.limits.min_rad).cwiseMin(config_.limits.max_rad);
      q_cmd_ = q;
      if (stop_velocity_.cwiseAbs().maxCoeff() == 0.0 && ++rest_ticks_ >= 3) {
        hal_.joints->disable();
        stop_kind_ = StopKind::kDisabling;
        stop_start_ns_ = t_ns_;
      }
      return;
    }
    case StopKind::kDrives: {
      q_cmd_ = joints_.q_rad;
      const hal::JointPower p = hal_.joints->power();
      if (p == hal::JointPower::kStopped || p == hal::JointPower::kDisabled || elapsed_s > 1.0) {
        hal_.joints->disable();
        stop_kind_ = StopKind::kDisabling;
        stop_start_ns_ = t_ns_;
      }
      return;
    }
    case StopKind::kDisabling: {
      q_cmd_ = have_prev_ ? q_prev_ : joints_.q_rad;
      const hal::JointPower p = hal_.joints->power();
      if (p == hal::JointPower::kDisabled || p == hal::JointPower::kFault || elapsed_s > 0.5) setPhase(Phase::kStopped);
      return;
    }
  }
}

void Firmware::freezeFaultRecords() {
  const int state = fault_report_state_.load(std::memory_order_acquire);
  if (state == 1) return;  // the previous report is still being written
  last_records_.copyOldestFirst(&fault_records_);
  fault_reported_ = supervisor_.cause();
  fault_report_state_.store(1, std::memory_order_release);
}

void Firmware::act(Action a) {
  handled_action_ = a;
  const safety::Fault& c = supervisor_.cause();
  std::snprintf(stop_reason_, sizeof stop_reason_, "fault %s: %s", safety::toString(c.kind), c.detail);
  event("fault %s (%s): %s", safety::toString(c.kind), safety::toString(c.severity), c.detail);
  freezeFaultRecords();
  switch (a) {
    case Action::kNone:
      return;
    case Action::kEStop:
      hal_.estop->trip();
      hal_.joints->disable();
      retreating_ = false;
      if (mission_active_) {
        mission_->stop();
        mission_active_ = false;
      }
      outcome_ = Outcome::kEStop;
      q_cmd_ = have_prev_ ? q_prev_ : joints_.q_rad;
      setPhase(Phase::kStopped);
      return;
    case Action::kStopDrives:
      hal_.joints->quickStop();
      if (phase_ == Phase::kStopped) return;
      beginStop(StopKind::kDrives, Outcome::kFailed);
      stopStep();
      return;
    case Action::kStopSmooth: {
      // A stop the process was asked for is not a failure of the mission (exit 5, not 1).
      const Outcome o = c.kind == FaultKind::kStopRequested ? Outcome::kStopped : Outcome::kFailed;
      if (phase_ == Phase::kStopped) {
        raiseOutcome(o);
        return;
      }
      if (phase_ == Phase::kEnabling || phase_ == Phase::kBoot) {
        stopUnpowered(o);
        return;
      }
      if (phase_ != Phase::kStopping) {
        // A signal during contact lifts the pen off the board before the ramp (this tick's
        // command is the mission's own).
        if (c.kind == FaultKind::kStopRequested && beginRetreat(o)) return;
        beginStop(StopKind::kRamp, o);
      } else {
        raiseOutcome(o);
      }
      if (stop_kind_ == StopKind::kRamp) stopStep();  // this tick's command is replaced by the ramp
      return;
    }
  }
}

void Firmware::takeSignals() {
  if (config_.signals == nullptr) return;
  const int n = config_.signals->count.load(std::memory_order_acquire);
  if (n == signals_seen_) return;
  const bool first = signals_seen_ == 0;
  // The first one on its own: a second that came before this tick is taken as "again" at the
  // next one, once the stop has begun.
  signals_seen_ = first ? 1 : n;
  const int sig = config_.signals->last.load(std::memory_order_relaxed);
  const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : sig == SIGHUP ? "SIGHUP" : "a signal";
  if (first) {
    char detail[64];
    std::snprintf(detail, sizeof detail, "%s received: stopping", name);
    safety::SupervisorInputs in;
    in.now_ns = t_ns_;
    in.tick = tick_;
    supervisor_.report(FaultKind::kStopRequested, in, 0, 0, -1, detail);
    return;  // the safety task acts on it this tick
  }
  // Again while stopping: the drives stop on their own quick-stop ramps, then disable.
  event("%s again: quick stop", name);
  raiseOutcome(Outcome::kStopped);
  if (phase_ == Phase::kStopping && stop_kind_ == StopKind::kRamp) {
    if (retreating_) {
      retreating_ = false;
      mission_->stop();
      mission_active_ = false;
    }
    hal_.joints->quickStop();
    stop_kind_ = StopKind::kDrives;
    stop_start_ns_ = t_ns_;
  }
}

RequestResult Firmware::handle(Request r) {
  RequestResult res;
  auto reply = [&](bool ok, const char* fmt, const char* arg) {
    res.ok = ok;
    std::snprintf(res.message, sizeof res.message, fmt, arg);
  };
  switch (r) {
    case Request::kPerfReset:
      resetPerf();
      reply(true, "perf counters reset%s", "");
      break;
    case Request::kEStop: {
      safety::SupervisorInputs in;
      in.now_ns = t_ns_;
      in.tick = tick_;
      supervisor_.report(FaultKind::kEStopRequest, in, 0, 0, -1, "e-stop from the console");
      reply(true, "e-stop tripped%s", "");
      break;
    }
    case Request::kMissionStop:
      if (stopMission("mission stopped from the console", Outcome::kFailed)) {
        reply(true, "stopping%s", "");
      } else {
        reply(false, "no mission is running (phase %s)", toString(phase_));
      }
      break;
    case Request::kMissionStart:
      if (phase_ == Phase::kReady) {
        start_requested_ = true;
        reply(true, "starting%s", "");
      } else if (phase_ != Phase::kStopped) {
        reply(false, "the mission is already under way (phase %s)", toString(phase_));
      } else if (supervisor_.latched() || hal_.estop->tripped()) {
        reply(false, "faults are latched (%s): reset first", safety::toString(supervisor_.cause().kind));
      } else {
        outcome_ = Outcome::kNone;
        start_requested_ = true;
        enable_start_ns_ = t_ns_;
        supervisor_.arm(t_ns_);
        hal_.joints->enable();
        setPhase(Phase::kEnabling);
        reply(true, "enabling the drives%s", "");
      }
      break;
    case Request::kReset:
      if (phase_ != Phase::kStopped) {
        reply(false, "the robot is not stopped (phase %s): stop it first", toString(phase_));
      } else if (hal_.estop->tripped() && !hal_.estop->reset()) {
        reply(false, "the e-stop line refused to re-arm%s", "");
      } else {
        supervisor_.reset();
        hal_.joints->resetFaults();
        handled_action_ = Action::kNone;
        reply(true, "faults cleared%s", "");
      }
      break;
  }
  return res;
}

bool Firmware::stopMission(const char* reason, Outcome outcome) {
  if (phase_ != Phase::kEnabling && phase_ != Phase::kReady && phase_ != Phase::kRunning) return false;
  std::snprintf(stop_reason_, sizeof stop_reason_, "%s", reason);
  event("%s", stop_reason_);
  if (phase_ == Phase::kEnabling) {
    stopUnpowered(outcome);
  } else {
    beginStop(StopKind::kRamp, outcome);
  }
  return true;
}

bool Firmware::endOfRun() {
  const double t = hal::toSeconds(t_ns_ - t0_ns_);
  if (config_.max_time_s > 0.0 && t >= config_.max_time_s) {
    if (phase_ == Phase::kEnabling || phase_ == Phase::kReady || phase_ == Phase::kRunning || phase_ == Phase::kBoot) {
      std::snprintf(stop_reason_, sizeof stop_reason_, "--max-time %.3f s reached before the mission ended",
                    config_.max_time_s);
      event("%s", stop_reason_);
      if (phase_ == Phase::kRunning || phase_ == Phase::kReady) {
        beginStop(StopKind::kRamp, Outcome::kFailed);
      } else {
        stopUnpowered(Outcome::kFailed);
      }
    }
    if (phase_ == Phase::kStopped || t >= config_.max_time_s + 5.0) return true;
  }
  if (phase_ != Phase::kStopped) return false;
  if (outcome_ == Outcome::kDevice || signals_seen_ > 0) return true;
  return !config_.keep_serving || console_closed_.load();
}

}  // namespace vgfc::firmware
