// The control loop: run() seals the heap and sleeps to each tick's absolute deadline, tick()
// runs the task table with its perf counters; the tasks that move data between the HAL, the
// mission, the supervisor and telemetry. What the mission task and a fault do to the run is
// run control (run_control.cpp).
#include "firmware/firmware.hpp"

#include <algorithm>
#include <cfenv>
#include <cstdio>
#include <chrono>
#include <cstring>
#include <thread>

#include "base/heap.hpp"

namespace vgfc::firmware {

using safety::Action;
using safety::FaultKind;

// The task table: name, rate (0: every tick), time budget at the 4 ms tick (kBudgetPeriod_s;
// scaled to a shorter period at init).
const Firmware::TaskDef Firmware::kTaskDefs[kTaskCount] = {
    {"sense", 0, 300, &Firmware::taskSense},
    {"cameras", 0, 800, &Firmware::taskCameras},
    {"requests", 0, 50, &Firmware::taskRequests},
    {"mission", 0, 1500, &Firmware::taskMission},
    {"safety", 0, 100, &Firmware::taskSafety},
    {"actuate", 0, 300, &Firmware::taskActuate},
    {"telemetry", 0, 50, &Firmware::taskTelemetry},
    {"publish", 50, 100, &Firmware::taskPublish},
};

int Firmware::run() {
  // The service thread starts first, so it keeps the ordinary scheduling policy: below the
  // loop once the loop thread turns real-time.
  loop_running_.store(true);
  service_ = std::thread(&Firmware::serviceMain, this);
  // The start-up report, on a board that asks for real time or has a platform to report on.
  if (config_.realtime.enabled || config_.realtime.cpus != 0 || hal_.platform != nullptr) {
    startRealtime(hal_.platform, config_.realtime, &realtime_);
    for (const char* line = realtime_.text; *line != '\0';) {
      const char* end = std::strchr(line, '\n');
      const int n = end ? static_cast<int>(end - line) : static_cast<int>(std::strlen(line));
      say("vgfc: %.*s\n", n, line);
      line += end ? n + 1 : n;
    }
    std::snprintf(snap_local_.realtime, sizeof snap_local_.realtime, "%s", realtime_.text);
  }
  // A board that requires real time and did not get it does not power the drives.
  const bool refused = realtime_.refused && config_.realtime.required;

  hal::Clock& clock = *hal_.clock;
  t0_ns_ = t_ns_ = clock.now();
  if (refused) {
    outcome_ = Outcome::kDevice;
    message_ = "real time refused and the board file requires it (realtime_required): see the report above";
    finished_ = true;
  } else {
    setPhase(Phase::kEnabling);
    hal_.joints->enable();
  }
  enable_start_ns_ = t0_ns_;
  supervisor_.arm(t0_ns_);
  heap_at_seal_ = heap::allocationsAfterSeal();
  heap::seal();  // from here on, nothing allocates: the loop, the service thread, the console
  if (config_.trap_fp) feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);

  hal::TimeNs next = t0_ns_;
  const bool simulated = clock.simulated();
  while (!finished_) {
    clock.sleepUntil(next);
    t_ns_ = clock.now();
    if (!simulated) {
      jitter_max_ns_ = std::max(jitter_max_ns_, t_ns_ - next);
      jitter_hist_.add(t_ns_ - next);
    }
    const std::int64_t cpu0 = simulated ? perfThreadCpuNs() : 0;
    tick();
    next += period_ns_;
    // Late: skip the missed deadlines, keep the phase of the schedule. A simulated clock is
    // late only when the scene stalls the loop (a hung process), and is treated the same way.
    const hal::TimeNs now = clock.now();
    // A simulated clock waits for the tick, so its own budget is the check: the tick's CPU
    // time (not the wall's, which other processes on the machine stretch) against the period,
    // what the same work would take on a real clock with the loop alone on its core. Counted
    // apart from the deadlines (budget_misses): the kernel's work for the thread (page
    // faults under memory pressure) is in it too, which a loaded host adds at random.
    const std::int64_t cpu = simulated ? perfThreadCpuNs() - cpu0 : 0;
    tick_cpu_max_ns_ = std::max(tick_cpu_max_ns_, cpu);
    if (cpu > period_ns_) ++budget_misses_;
    if (now > next) {
      const hal::TimeNs missed = (now - next) / period_ns_ + 1;
      next += missed * period_ns_;
      deadline_misses_ += static_cast<std::uint64_t>(missed);
      misses_in_row_ += static_cast<int>(missed);
    } else {
      misses_in_row_ = 0;
    }
    finished_ = endOfRun();
  }

  if (config_.trap_fp) fedisableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  loop_summary_.heap_allocs_after_seal = heap::allocationsAfterSeal() - heap_at_seal_;
  loop_running_.store(false);
  service_stop_.store(true);
  service_.join();
  heap::unseal();

  loop_summary_.ticks = tick_;
  loop_summary_.sim_time_s = hal::toSeconds(t_ns_ - t0_ns_);
  loop_summary_.deadline_misses = deadline_misses_;
  loop_summary_.budget_misses = budget_misses_;
  loop_summary_.tick_cpu_max_us = static_cast<double>(tick_cpu_max_ns_) * 1e-3;
  loop_summary_.tick_mean_us = tick_perf_.meanUs();
  loop_summary_.tick_max_us = tick_perf_.maxUs();
  loop_summary_.tick_p99_us = tick_hist_.percentileUs(0.99);
  loop_summary_.jitter_max_us = static_cast<double>(jitter_max_ns_) * 1e-3;
  loop_summary_.jitter_p99_us = jitter_hist_.percentileUs(0.99);
  loop_summary_.telemetry_rows = telemetry_rows_.load();
  loop_summary_.telemetry_dropped = telemetry_dropped_.load();
  loop_summary_.telemetry_keep_every = telemetry_keep_every_.load();
  if (csv_.isOpen() && !csv_.close() && !telemetry_lost_reported_) {
    // The last rows (after the loop) did not make it: the same fault, reported late.
    telemetry_lost_reported_ = true;
    safety::SupervisorInputs in;
    in.now_ns = t_ns_;
    in.tick = tick_;
    supervisor_.report(FaultKind::kTelemetryLost, in, 0, 0, -1, "telemetry.csv: the last rows could not be written");
  }
  if (telemetry_lost_reported_) {
    raiseOutcome(Outcome::kFailed);
    say("vgfc: telemetry.csv holds the rows written before the failure (%llu)\n",
        static_cast<unsigned long long>(csv_.rows()));
  }
  if (recorder_.isOpen() && !recorder_.close())
    say("vgfc: warning: %llu recorded frames could not be written to %s\n",
        static_cast<unsigned long long>(recorder_.failed()), config_.record_dir.c_str());
  if (!writeSummary()) raiseOutcome(Outcome::kFailed);
  if (message_.empty()) message_ = stop_reason_;
  return exitCode(outcome_);
}

void Firmware::tick() {
  const std::int64_t start = perfNowNs();
  for (int i = 0; i < kTaskCount; ++i) {
    // The snapshot is also published at the end of a tick that answered a request, so the
    // console's next command sees what the request did.
    const bool forced = answer_pending_ && kTaskDefs[i].run == &Firmware::taskPublish;
    if (tick_ % static_cast<std::uint64_t>(dividers_[static_cast<std::size_t>(i)]) != 0 && !forced) continue;
    const std::int64_t t0 = perfNowNs();
    (this->*kTaskDefs[i].run)();
    TaskStats& task = tasks_[static_cast<std::size_t>(i)];
    task.perf.add(perfNowNs() - t0, task.budget_us * 1000LL);
  }
  if (config_.simulation != nullptr)
    config_.simulation->on_phase(phase_ == Phase::kRunning && mission_out_.phase != nullptr ? mission_out_.phase : "");
  const std::int64_t elapsed = perfNowNs() - start;
  tick_perf_.add(elapsed, period_ns_);
  tick_hist_.add(elapsed);
  last_tick_us_ = static_cast<float>(elapsed * 1e-3);
  ++tick_;
}

TickInputs Firmware::inputs() const {
  TickInputs in;
  in.t_ns = t_ns_;
  in.t_s = hal::toSeconds(t_ns_ - t0_ns_);
  in.dt_s = period_s_;
  in.tick = tick_;
  in.joints = &joints_;
  in.force_status = force_status_;
  in.wrench = &wrench_;
  for (int k = 0; k < hal::kCameraCount; ++k)
    in.frames[static_cast<std::size_t>(k)] = new_frame_[static_cast<std::size_t>(k)] ? &frames_[static_cast<std::size_t>(k)] : nullptr;
  in.q_cmd_prev = &q_prev_;
  return in;
}

void Firmware::applyParams() {
  const std::uint64_t v = params_->version();
  if (v == params_seen_) return;
  params_seen_ = v;
  decimate_ = static_cast<int>(params_->get(param_base_ + kTelemetryDecimate));
  const int filter = static_cast<int>(params_->get(param_base_ + kForceFilter));
  if (hal_.force->filter() != filter && !hal_.force->setFilter(filter))
    event("warning: the force sensor refused filter %d", filter);
}

void Firmware::taskSense() {
  hal_.joints->read(&joints_);
  force_status_ = hal_.force->read(&wrench_);
}

void Firmware::taskCameras() {
  for (int k = 0; k < hal::kCameraCount; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (new_frame_[i]) hal_.cameras[i]->release();
    const hal::CameraStatus s = hal_.cameras[i]->grab(&frames_[i]);
    new_frame_[i] = s == hal::CameraStatus::kNewFrame;
    camera_error_[i] = s == hal::CameraStatus::kError;
    if (new_frame_[i] && recorder_.isOpen()) recorder_.offer(k, frames_[i], hal::toSeconds(frames_[i].stamp_ns - t0_ns_));
  }
}

void Firmware::taskSafety() {
  safety::SupervisorInputs in;
  in.now_ns = t_ns_;
  in.tick = tick_;
  in.dt_s = period_s_;
  in.commanding = phase_ == Phase::kRunning || (phase_ == Phase::kStopping && stop_kind_ == StopKind::kRamp);
  in.q_cmd = &q_cmd_;
  in.q_prev_cmd = have_prev_ ? &q_prev_ : nullptr;
  in.power = hal_.joints->power();
  in.joint_faults = hal_.joints->faults();
  in.force_status = force_status_;
  in.wrench = &wrench_;
  in.cameras_required = mission_active_ && mission_->needsCameras();
  in.new_frame = new_frame_;
  in.camera_error = camera_error_;
  in.deadline_misses_in_row = misses_in_row_;
  const Action a = supervisor_.check(in);
  if (static_cast<int>(a) > static_cast<int>(handled_action_)) act(a);
  // The e-stop line's pulse train goes on only from here: it stops with the tick, and with a
  // supervisor that no longer runs (hal/estop.hpp).
  if (!hal_.estop->tripped()) hal_.estop->refresh();
}

void Firmware::taskActuate() {
  if (!q_cmd_.allFinite()) q_cmd_ = have_prev_ ? q_prev_ : joints_.q_rad;  // never NaN to an actuator
  hal_.joints->command(q_cmd_);
  if (phase_ == Phase::kRunning && mission_out_.gripper_closed != gripper_closed_) {
    if (hal_.gripper->setClosed(mission_out_.gripper_closed)) gripper_closed_ = mission_out_.gripper_closed;
  }
  q_prev2_ = have_prev_ ? q_prev_ : q_cmd_;
  q_prev_ = q_cmd_;
  have_prev_ = true;
}

void Firmware::taskTelemetry() {
  telemetry::Record r;
  r.t_ns = t_ns_ - t0_ns_;
  r.tick = tick_;
  r.phase = static_cast<std::uint8_t>(phase_);
  r.power = static_cast<std::uint8_t>(hal_.joints->power());
  r.force_status = static_cast<std::uint8_t>(force_status_);
  r.force_saturated = wrench_.saturated_mask;
  r.gripper_closed = gripper_closed_ ? 1 : 0;
  r.new_frames = static_cast<std::uint8_t>((new_frame_[0] ? 1 : 0) | (new_frame_[1] ? 2 : 0));
  r.faults = supervisor_.mask();
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    r.q_rad[i] = joints_.q_rad[j];
    r.qd_rad_s[i] = joints_.qd_rad_s[j];
    r.q_cmd_rad[i] = q_cmd_[j];
  }
  for (int a = 0; a < 3; ++a) {
    r.force_n[static_cast<std::size_t>(a)] = wrench_.force_n[a];
    r.torque_nm[static_cast<std::size_t>(a)] = wrench_.torque_nm[a];
  }
  for (int k = 0; k < hal::kCameraCount; ++k) r.frame_seq[static_cast<std::size_t>(k)] = frames_[static_cast<std::size_t>(k)].sequence;
  // CPU time is not part of a simulated run's telemetry: that stays byte-identical run to run.
  r.tick_us = hal_.clock->simulated() ? 0.0f : last_tick_us_;
  const hal::JointBusStats bus = hal_.joints->busStats();
  r.can_state = bus.state;
  r.can_rx_dropped = static_cast<std::uint32_t>(bus.rx_dropped);
  r.can_tx_refused = static_cast<std::uint32_t>(bus.tx_refused);
  if (phase_ == Phase::kRunning) r.mission = mission_out_.channels;
  if (telemetry_failed_.load(std::memory_order_acquire) && !telemetry_lost_reported_) {
    // The record of the run is being lost (a full disk): the run cannot be judged; stop.
    telemetry_lost_reported_ = true;
    char detail[96];
    std::snprintf(detail, sizeof detail, "telemetry.csv: a write failed (%s)", std::strerror(telemetry_errno_.load()));
    safety::SupervisorInputs in;
    in.now_ns = t_ns_;
    in.tick = tick_;
    supervisor_.report(FaultKind::kTelemetryLost, in, 0, 0, -1, detail);
  }
  last_records_.push(r);
  if (tick_ % static_cast<std::uint64_t>(decimate_) != 0) return;
  if (hal_.clock->simulated()) {
    // Simulated time waits for the disk: the run stays deterministic, nothing is dropped.
    while (!ring_.push(r)) std::this_thread::sleep_for(std::chrono::microseconds(50));
    return;
  }
  if (!ring_.push(r)) {
    telemetry_dropped_.fetch_add(1, std::memory_order_relaxed);
    safety::SupervisorInputs in;
    in.now_ns = t_ns_;
    in.tick = tick_;
    supervisor_.report(FaultKind::kTelemetryDropped, in, 0, 0, -1, "telemetry ring full: a record was dropped");
  }
}

void Firmware::resetPerf() {
  for (TaskStats& t : tasks_) t.perf.reset();
  tick_perf_.reset();
  tick_hist_.reset();
  jitter_hist_.reset();
  jitter_max_ns_ = 0;
  deadline_misses_ = 0;
  budget_misses_ = 0;
  tick_cpu_max_ns_ = 0;
}

}  // namespace vgfc::firmware
