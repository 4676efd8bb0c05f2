// The firmware: boot, the control loop and its service thread, shutdown (docs/architecture.md).
//
// init() (may allocate) registers parameters, arms the supervisor, opens the telemetry files
// and creates the service thread. run() sets up real time where the board asks for it
// (warning, not failing, where refused), enables the drives, seals the heap and runs the loop:
// each tick sleeps to its absolute deadline on the board's clock (a simulated clock advances
// the world there: lockstep) and runs the static task table
//   sense      read joint state and wrench
//   cameras    take any new frame from each camera
//   requests   what the console asked for
//   mission    the mission's step (or the enable, stop and hold logic around it)
//   safety     the supervisor checks inputs and the command; faults stop or e-stop the robot
//   actuate    the set-point to the drives, the gripper
//   telemetry  one record into the ring (and the last-records ring kept for fault reports)
//   publish    the console snapshot (50 Hz)
// with per-task perf counters (runs, mean, max, overruns of the budget), a tick-time
// histogram, wake-up jitter and deadline misses. The service thread, below the loop, drains
// telemetry to telemetry.csv, writes fault reports, prints progress to stderr and serves the
// console from the snapshot; the loop never waits for it, except on a simulated board, where
// a full telemetry ring makes the loop wait so that no record is lost (determinism).
// When the run ends the robot is stopped and disabled, the heap unsealed, the files closed and
// summary.json written.
//
// One class, its jobs in files of their own: firmware.cpp boot (parameters, init), loop.cpp the
// loop and its data tasks, run_control.cpp the phases, stops and fault actions, service.cpp the
// service thread and the console's exchange, summary.cpp summary.json.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "base/named_enum.hpp"
#include "base/static_vector.hpp"
#include "console/backend.hpp"
#include "console/console.hpp"
#include "firmware/board_api.hpp"
#include "firmware/frame_recorder.hpp"
#include "firmware/perf.hpp"
#include "firmware/realtime.hpp"
#include "firmware/signals.hpp"
#include "mission/mission.hpp"
#include "hal/hal.hpp"
#include "robot/irb2000.hpp"
#include "safety/last_records.hpp"
#include "base/params.hpp"
#include "safety/supervisor.hpp"
#include "telemetry/csv_writer.hpp"
#include "telemetry/record.hpp"
#include "telemetry/ring.hpp"

namespace vgfc::firmware {

// The loop hosts one mission (src/mission) through its interface.
using mission::Mission;
using mission::MissionOutput;
using mission::MissionReport;
using mission::MissionState;
using mission::TickInputs;

#define VGFC_FIRMWARE_PHASE(X) \
  X(kBoot, "boot")             \
  X(kEnabling, "enabling")     \
  X(kReady, "ready")           \
  X(kRunning, "running")       \
  X(kStopping, "stopping")     \
  X(kStopped, "stopped")
VGFC_NAMED_ENUM(Phase, std::uint8_t, VGFC_FIRMWARE_PHASE)

// How a run ended, and its exit code (exit_codes.hpp).
#define VGFC_FIRMWARE_OUTCOME(X) \
  X(kNone, "none")               \
  X(kDone, "done")               \
  X(kStopped, "stopped")         \
  X(kFailed, "failed")           \
  X(kDevice, "device")           \
  X(kEStop, "estop")
VGFC_NAMED_ENUM(Outcome, std::uint8_t, VGFC_FIRMWARE_OUTCOME)  // in order of precedence
int exitCode(Outcome o);

struct FirmwareConfig {
  std::string board_name = "?";
  std::string mission_name;
  std::string scene_name;
  std::uint64_t seed = 1;
  double camera_fps = 0.0;  // the cameras' nominal frame rate (the vision's rate); 0: not known
  double enable_timeout_s = 5.0;
  double max_time_s = 0.0;       // 0: none
  RealtimeRequest realtime;      // lock memory, loop at SCHED_FIFO on the board's CPUs
  bool trap_fp = false;          // FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW trap in the loop
  bool auto_start = true;        // start the mission as soon as the drives are enabled
  bool keep_serving = false;     // after the mission, hold and serve the console until it closes
  bool quiet = false;            // no progress on stderr
  double status_period_s = 1.0;  // wall time between status lines on stderr
  std::string out_dir;           // telemetry.csv, summary.json, fault_records.csv ("": none)
  std::string record_dir;        // the cameras' frames (frame_recorder.hpp; "": none)
  JointLimits limits = irb2000Limits();
  Irb2000Geometry geometry;
  // The stop signals the process counts (signals.hpp); null: none.
  const StopSignals* signals = nullptr;
  // The simulated world's hooks (BoardOps::simulation); null on a real board.
  const SimulationOps* simulation = nullptr;
};

// Firmware parameters (registered by registerFirmwareParams).
enum FirmwareParam : int { kLoopRateHz, kTelemetryDecimate, kForceFilter, kTelemetryMaxMb, kFirmwareParamCount };
extern const ParamDef kFirmwareParams[kFirmwareParamCount];
// Init only: adds the firmware and safety groups (once). Returns false if the table refuses.
bool registerFirmwareParams(ParamTable* params);

struct TaskStats {
  const char* name;
  int rate_hz;
  int budget_us;
  PerfCounter perf;
};

constexpr int kTaskCount = 8;
// The period the task table's budgets are written for (250 Hz); see Firmware::init.
constexpr double kBudgetPeriod_s = 0.004;
constexpr std::size_t kTelemetryCapacity = 4096;
constexpr int kLastRecords = 64;

struct LoopSummary {
  std::uint64_t ticks = 0;
  double sim_time_s = 0.0;
  std::uint64_t deadline_misses = 0;
  // The ticks whose own work (the loop thread's CPU time) exceeded the period: on a simulated
  // board, whose clock is not paced by the wall, the deadline check (not in deadline_misses).
  std::uint64_t budget_misses = 0;
  double tick_cpu_max_us = 0;
  double tick_mean_us = 0, tick_max_us = 0, tick_p99_us = 0, jitter_max_us = 0, jitter_p99_us = 0;
  std::uint64_t heap_allocs_after_seal = 0;
  std::uint64_t telemetry_rows = 0, telemetry_dropped = 0;
  std::uint64_t telemetry_keep_every = 1;  // 1: every record; 2^k once the size limit thinned it
};

class Firmware : public console::ConsoleBackend {
 public:
  Firmware(const hal::Hal& hal, Mission* mission, ParamTable* params, const FirmwareConfig& config);
  ~Firmware() override;
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  // Init only. Returns 0, or an exit code with the reason in *error.
  int init(std::string* error);
  // Runs to the end; returns the exit code. The reason for a non-zero code is message().
  int run();
  const std::string& message() const { return message_; }

  // After run().
  Outcome outcome() const { return outcome_; }
  // What the loop thread got at the start of run() (the start-up report).
  const RealtimeStatus& realtimeStatus() const { return realtime_; }
  const LoopSummary& summary() const { return loop_summary_; }
  const safety::Supervisor& supervisor() const { return supervisor_; }
  const std::array<TaskStats, kTaskCount>& tasks() const { return tasks_; }
  Phase phase() const { return phase_; }
  std::uint64_t ticks() const { return tick_; }

  // ConsoleBackend (called from the service thread).
  void snapshot(console::Snapshot* out) override;
  console::RequestResult request(console::Request r) override;
  ParamTable* params() override { return params_; }
  const char* version() const override;

 private:
  enum class StopKind : std::uint8_t { kRamp, kDrives, kDisabling };
  struct Event {
    hal::TimeNs t_ns = 0;
    char text[200] = {};
  };
  struct TaskDef {
    const char* name;
    int rate_hz;  // 0: every tick
    int budget_us;
    void (Firmware::*run)();
  };
  static const TaskDef kTaskDefs[kTaskCount];

  // The loop (loop.cpp).
  void tick();
  void taskSense();
  void taskCameras();
  void taskSafety();
  void taskActuate();
  void taskTelemetry();
  TickInputs inputs() const;
  void applyParams();
  void resetPerf();

  // Run control (run_control.cpp).
  void taskMission();
  void setPhase(Phase p);
  // The outcome only rises, in the order of Outcome (the worst one stands).
  void raiseOutcome(Outcome o);
  // Before the drives follow a command (boot, enabling): disable them and stop at once.
  void stopUnpowered(Outcome o);
  void beginStop(StopKind kind, Outcome outcome);
  // A signal's stop while the mission runs: the mission's safe exit first (the pen lifted off
  // the board, Mission::beginSafeExit), then the ramp. False when the mission has none.
  bool beginRetreat(Outcome outcome);
  // The ramp to rest from enabling, ready or running (false in any other phase), for reason.
  bool stopMission(const char* reason, Outcome outcome);
  void stopStep();
  void act(safety::Action a);
  void freezeFaultRecords();
  console::RequestResult handle(console::Request r);
  // A new stop signal: the first stops the robot through the supervisor, a later one makes the
  // stop the drives' quick stop.
  void takeSignals();
  bool endOfRun();

  // The service thread and the console's exchange with the loop (service.cpp).
  void taskRequests();
  void taskPublish();
  void event(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void serviceMain();
  void serviceOnce();
  void statusLine();
  void writeFaultReport();
  void say(const char* fmt, ...) __attribute__((format(printf, 2, 3)));

  // After the loop (summary.cpp).
  // False (with message_ set) if summary.json could not be written.
  bool writeSummary();

  hal::Hal hal_;
  Mission* mission_;
  ParamTable* params_;
  FirmwareConfig config_;
  Irb2000 robot_;
  safety::Supervisor supervisor_;
  int param_base_ = -1;
  int stop_decel_param_ = -1;
  std::uint64_t params_seen_ = ~0ull;

  // Loop state.
  double period_s_ = 0.004;
  hal::TimeNs period_ns_ = 4'000'000;
  hal::TimeNs t0_ns_ = 0, t_ns_ = 0, enable_start_ns_ = 0, stop_start_ns_ = 0;
  std::uint64_t tick_ = 0;
  Phase phase_ = Phase::kBoot;
  Outcome outcome_ = Outcome::kNone;
  RealtimeStatus realtime_;
  char version_[64] = {};
  StopKind stop_kind_ = StopKind::kRamp;
  // The first part of a ramp stop: the mission still steps, bringing its tool clear, until it
  // is (or kRetreatMaxS has passed); the ramp to rest follows.
  bool retreating_ = false;
  static constexpr double kRetreatMaxS = 10.0;
  safety::Action handled_action_ = safety::Action::kNone;
  bool start_requested_ = false;
  bool mission_active_ = false;
  int rest_ticks_ = 0;
  hal::JointState joints_;
  hal::WrenchSample wrench_;
  hal::ForceStatus force_status_ = hal::ForceStatus::kStale;
  std::array<hal::Frame, hal::kCameraCount> frames_{};
  std::array<bool, hal::kCameraCount> new_frame_{};
  std::array<bool, hal::kCameraCount> camera_error_{};
  Joints q_cmd_ = Joints::Zero(), q_prev_ = Joints::Zero(), q_prev2_ = Joints::Zero();
  Joints stop_velocity_ = Joints::Zero();
  bool have_prev_ = false;
  MissionOutput mission_out_;
  bool gripper_closed_ = false;
  int decimate_ = 1;
  std::uint64_t last_ring_refusals_ = 0;
  char stop_reason_[160] = {};

  // Perf.
  std::array<TaskStats, kTaskCount> tasks_{};
  std::array<int, kTaskCount> dividers_{};
  LatencyHistogram tick_hist_;
  LatencyHistogram jitter_hist_;  // wake-up lateness against the deadline (real clocks only)
  PerfCounter tick_perf_;
  std::int64_t jitter_max_ns_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t budget_misses_ = 0;
  std::int64_t tick_cpu_max_ns_ = 0;
  int misses_in_row_ = 0;
  float last_tick_us_ = 0.0f;

  // Telemetry and reports.
  telemetry::SpscRing<telemetry::Record, kTelemetryCapacity> ring_;
  telemetry::SpscRing<Event, 64> events_;
  safety::LastRecords<telemetry::Record, kLastRecords> last_records_;
  StaticVector<telemetry::Record, kLastRecords> fault_records_;  // frozen for the report
  std::atomic<int> fault_report_state_{0};  // 0 none, 1 ready for the service thread, 2 written
  safety::Fault fault_reported_;
  telemetry::CsvWriter csv_;
  FrameRecorder recorder_;
  telemetry::CsvWriter fault_csv_;
  std::atomic<std::uint64_t> telemetry_rows_{0};
  std::atomic<std::uint64_t> telemetry_dropped_{0};
  // Set by the service thread when telemetry.csv refuses a write (errno in telemetry_errno_);
  // the loop turns it into the telemetry_lost fault.
  std::atomic<bool> telemetry_failed_{false};
  std::atomic<int> telemetry_errno_{0};
  bool telemetry_lost_reported_ = false;
  // Service thread: the size limit of telemetry.csv (TLM_MAX_MB). Past half of it one record in
  // two is written, past three quarters one in four, and so on: the file stays under the limit
  // and still covers the whole run.
  std::uint64_t telemetry_limit_bytes_ = 0, telemetry_next_halving_ = 0, telemetry_seen_ = 0;
  std::atomic<std::uint64_t> telemetry_keep_every_{1};
  int signals_seen_ = 0;

  // Console and service thread.
  std::unique_ptr<console::Console> console_;
  std::mutex snap_mutex_;
  console::Snapshot snap_shared_;
  console::Snapshot snap_local_;
  std::mutex request_mutex_;
  std::uint64_t request_id_ = 0, request_done_ = 0;
  console::Request request_kind_ = console::Request::kPerfReset;
  console::RequestResult request_result_;
  // Loop side: the answer waits for the tick's publish.
  console::RequestResult pending_result_;
  std::uint64_t answered_id_ = 0;
  bool answer_pending_ = false;
  std::atomic<bool> loop_running_{false};
  std::atomic<bool> service_stop_{false};
  std::atomic<bool> console_closed_{false};
  std::thread service_;
  std::int64_t last_status_wall_ns_ = 0;
  bool finished_ = false;

  std::string message_;
  LoopSummary loop_summary_;
  std::uint64_t heap_at_seal_ = 0;
};

}  // namespace vgfc::firmware
