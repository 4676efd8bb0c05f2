// The real-time start-up (firmware/realtime, hal/posix PosixPlatform): what the report says
// against the kernel's own account in /proc, the refusals an unprivileged process gets, the
// board file's realtime_required stopping the boot before the drives are powered, and the board
// keys it reads (cpu_affinity, realtime_required, the CAN interface's set-up).
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <sched.h>
#include <sstream>
#include <string>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "firmware/firmware.hpp"
#include "firmware/realtime.hpp"
#include "hal/common/board_config.hpp"
#include "io/board_file.hpp"
#include "hal/null/null_hal.hpp"
#include "hal/null/stepped_clock.hpp"
#include "hal/posix/posix_platform.hpp"
#include "mission/hold/hold_mission.hpp"

namespace vgfc::firmware {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// A field of this thread's /proc/thread-self/status ("Cpus_allowed_list" ...).
std::string statusField(const char* name) {
  std::istringstream s(readFile("/proc/thread-self/status"));
  std::string line;
  const std::string key = std::string(name) + ":";
  while (std::getline(s, line))
    if (line.rfind(key, 0) == 0) {
      std::string v = line.substr(key.size());
      v.erase(0, v.find_first_not_of(" \t"));
      return v;
    }
  return "";
}

// Fields 40 (rt_priority) and 41 (policy) of /proc/thread-self/stat (proc(5)).
void schedFromProc(int* rt_priority, int* policy) {
  const std::string stat = readFile("/proc/thread-self/stat");
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));  // after "pid (comm) "
  std::string f;
  for (int field = 3; rest >> f; ++field) {
    if (field == 40) *rt_priority = std::stoi(f);
    if (field == 41) {
      *policy = std::stoi(f);
      return;
    }
  }
}

TEST(CpuList, RangesAndSingles) {
  char buf[64];
  formatCpuList(0, buf, sizeof buf);
  EXPECT_STREQ(buf, "");
  formatCpuList(0x1, buf, sizeof buf);
  EXPECT_STREQ(buf, "0");
  formatCpuList(0xF, buf, sizeof buf);
  EXPECT_STREQ(buf, "0-3");
  formatCpuList((1ull << 63) | 0x3A, buf, sizeof buf);
  EXPECT_STREQ(buf, "1,3-5,63");
  char tiny[4];
  formatCpuList(0x15, tiny, sizeof tiny);  // "0,2,4" truncated, still terminated
  EXPECT_EQ(std::string(tiny), "0,2");
}

// PosixPlatform against /proc, on a thread of its own (the test's thread keeps its settings).
TEST(PosixPlatformReport, AgreesWithTheKernelsAccount) {
  std::thread t([] {
    hal::PosixPlatform p;
    const hal::RealtimeResult pin = p.pinThread(0x1);
    ASSERT_TRUE(pin.granted) << pin.message;  // CPU 0 is always there
    const hal::RealtimeResult fifo = p.makeThreadRealtime(3);
    hal::RealtimeReport r;
    p.report(&r);
    EXPECT_EQ(r.cpus, 0x1u);
    EXPECT_EQ(statusField("Cpus_allowed_list"), "0");
    int prio = -1, policy = -1;
    schedFromProc(&prio, &policy);
    EXPECT_EQ(r.fifo, policy == SCHED_FIFO);
    EXPECT_EQ(r.priority, prio);
    EXPECT_EQ(fifo.granted, r.fifo) << fifo.message;
    if (fifo.granted) {
      EXPECT_EQ(prio, 3);
    } else {
      EXPECT_NE(std::string(fifo.message).find("RLIMIT_RTPRIO"), std::string::npos) << fifo.message;
    }
    const std::string slack = readFile("/proc/thread-self/timerslack_ns");
    if (!slack.empty()) {
      EXPECT_EQ(r.timer_slack_ns, std::stol(slack));
    }
    EXPECT_EQ(r.online_cpus, static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
    EXPECT_FALSE(r.memory_locked);  // lockMemory was not asked for
    std::string cs = readFile("/sys/devices/system/clocksource/clocksource0/current_clocksource");
    if (!cs.empty() && cs.back() == '\n') cs.pop_back();
    EXPECT_EQ(std::string(r.clocksource), cs);
    EXPECT_NE(std::string(r.kernel).find("Linux"), std::string::npos) << r.kernel;
  });
  t.join();
}

TEST(PosixPlatformReport, LockedMemoryIsTheProcessesVmLck) {
  hal::PosixPlatform p;
  const hal::RealtimeResult m = p.lockMemory();
  hal::RealtimeReport r;
  p.report(&r);
  const long vmlck = std::stol(statusField("VmLck"));
  munlockall();
  EXPECT_EQ(r.memory_locked, m.granted) << m.message;
  if (m.granted) {  // NOLINT
    EXPECT_GT(r.locked_kb, 1000);  // the whole resident test binary
    EXPECT_NEAR(static_cast<double>(r.locked_kb), static_cast<double>(vmlck), 0.05 * vmlck + 256);
  }
}

// An unprivileged process (a child turned into nobody) is refused, and the report says why,
// naming the limit to raise; with realtime_required it says the controller will not start.
TEST(StartRealtime, AnUnprivilegedProcessIsRefusedAndToldWhy) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to become an unprivileged user";
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    rlimit none{0, 0};
    setrlimit(RLIMIT_RTPRIO, &none);
    setrlimit(RLIMIT_MEMLOCK, &none);
    if (setgid(65534) != 0 || setuid(65534) != 0) _exit(9);
    hal::PosixPlatform p;
    RealtimeRequest req;
    req.enabled = req.required = true;
    RealtimeStatus st;
    startRealtime(&p, req, &st);
    (void)!write(fds[1], st.text, std::strlen(st.text));
    _exit(st.refused ? 3 : 0);
  }
  close(fds[1]);
  std::string text;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3) << text;
  EXPECT_NE(text.find("scheduler: SCHED_OTHER"), std::string::npos) << text;
  EXPECT_NE(text.find("memory: not locked (RLIMIT_MEMLOCK 0 kB)"), std::string::npos) << text;
  EXPECT_NE(text.find("error: mlockall(MCL_CURRENT | MCL_FUTURE) refused"), std::string::npos) << text;
  EXPECT_NE(text.find("error: SCHED_FIFO priority 80 refused: Operation not permitted (RLIMIT_RTPRIO 0"), std::string::npos)
      << text;
  EXPECT_NE(text.find("the controller does not start"), std::string::npos) << text;
}

// A platform that grants or refuses as told, and counts what it was asked.
class FakePlatform : public hal::Platform {
 public:
  bool grant_lock = true, grant_fifo = true, grant_pin = true;
  int locks = 0, fifos = 0, pins = 0;
  hal::RealtimeResult lockMemory() override { return answer(grant_lock, &locks, "mlockall refused: test"); }
  hal::RealtimeResult makeThreadRealtime(int priority) override {
    priority_ = priority;
    return answer(grant_fifo, &fifos, "SCHED_FIFO refused: test");
  }
  hal::RealtimeResult pinThread(std::uint64_t cpus) override {
    cpus_ = cpus;
    return answer(grant_pin, &pins, "CPU affinity refused: test");
  }
  void report(hal::RealtimeReport* out) const override {
    *out = hal::RealtimeReport{};
    out->fifo = grant_fifo && fifos > 0;
    out->priority = out->fifo ? priority_ : 0;
    out->memory_locked = grant_lock && locks > 0;
    out->locked_kb = out->memory_locked ? 4096 : 0;
    out->cpus = grant_pin && pins > 0 ? cpus_ : 0x3;
    out->online_cpus = 2;
    out->preempt_rt = true;
    std::snprintf(out->kernel, sizeof out->kernel, "Linux test PREEMPT_RT");
    out->timer_slack_ns = 0;
    std::snprintf(out->clocksource, sizeof out->clocksource, "tsc");
  }

 private:
  static hal::RealtimeResult answer(bool grant, int* count, const char* why) {
    ++*count;
    hal::RealtimeResult r;
    r.granted = grant;
    std::snprintf(r.message, sizeof r.message, "%s", grant ? "granted" : why);
    return r;
  }
  int priority_ = 0;
  std::uint64_t cpus_ = 0;
};

TEST(StartRealtime, ReportsEachItemAndOnlyAsksWhatTheBoardAsks) {
  FakePlatform p;
  RealtimeRequest req;
  RealtimeStatus st;
  startRealtime(&p, req, &st);  // the board asks nothing
  EXPECT_EQ(p.locks + p.fifos + p.pins, 0);
  EXPECT_FALSE(st.requested);
  EXPECT_FALSE(st.refused);
  EXPECT_NE(std::string(st.text).find("note: the board file does not ask for real time"), std::string::npos);

  req.enabled = true;
  req.cpus = 0x2;
  startRealtime(&p, req, &st);
  EXPECT_EQ(p.locks, 1);
  EXPECT_EQ(p.fifos, 1);
  EXPECT_EQ(p.pins, 1);
  EXPECT_FALSE(st.refused);
  const std::string text = st.text;
  EXPECT_EQ(text,
            "scheduler: SCHED_FIFO priority 80 (RLIMIT_RTPRIO unlimited)\n"
            "memory: locked, 4096 kB (RLIMIT_MEMLOCK unlimited)\n"
            "cpu affinity: 1 of 2 online (the board asks 1)\n"
            "kernel: Linux test PREEMPT_RT\n"
            "timer slack: 0 ns\n"
            "clock source: tsc\n");

  p.grant_fifo = false;
  startRealtime(&p, req, &st);
  EXPECT_TRUE(st.refused);
  EXPECT_NE(std::string(st.text).find("warning: SCHED_FIFO refused: test"), std::string::npos) << st.text;
  EXPECT_EQ(std::string(st.text).find("error:"), std::string::npos) << st.text;

  req.required = true;
  startRealtime(&p, req, &st);
  EXPECT_NE(std::string(st.text).find("error: SCHED_FIFO refused: test"), std::string::npos) << st.text;
  EXPECT_NE(std::string(st.text).find("error: the board file requires real time"), std::string::npos) << st.text;

  startRealtime(nullptr, req, &st);
  EXPECT_NE(std::string(st.text).find("no real-time platform"), std::string::npos);
}

// The firmware on the null HAL with a platform that refuses: with realtime_required the run
// ends before the drives are enabled (exit 3); without it the run goes on with the warning.
int runHold(FakePlatform* platform, bool required, std::unique_ptr<Firmware>* fw_out, hal::NullJoints* joints) {
  static hal::SteppedClock clock;
  static hal::NullForceSensor force{&clock};
  static hal::NullCamera cams[2];
  static hal::NullGripper gripper;
  static hal::NullEStop estop;
  static ParamTable params;
  static mission::HoldMission mission;
  static bool ready = false;
  std::string err;
  if (!ready) {
    mission::MissionContext ctx;
    ctx.params = &params;
    EXPECT_TRUE(mission.init(ctx, &err)) << err;
    EXPECT_TRUE(registerFirmwareParams(&params));
    EXPECT_EQ(params.setByName("MIS_HOLD_S", 0.2, true), ParamStatus::kOk);
    ready = true;
  }
  hal::Hal h;
  h.clock = &clock;
  h.joints = joints;
  h.force = &force;
  h.cameras = {&cams[0], &cams[1]};
  h.gripper = &gripper;
  h.estop = &estop;
  h.platform = platform;
  FirmwareConfig fc;
  fc.quiet = true;
  fc.realtime.enabled = true;
  fc.realtime.required = required;
  *fw_out = std::make_unique<Firmware>(h, &mission, &params, fc);
  EXPECT_EQ((*fw_out)->init(&err), 0) << err;
  return (*fw_out)->run();
}

TEST(FirmwareRealtime, RequiredAndRefusedStopsBeforeTheDrivesArePowered) {
  FakePlatform p;
  p.grant_lock = false;
  std::unique_ptr<Firmware> fw;
  hal::NullJoints joints;
  EXPECT_EQ(runHold(&p, true, &fw, &joints), 3);
  EXPECT_EQ(fw->outcome(), Outcome::kDevice);
  EXPECT_NE(fw->message().find("realtime_required"), std::string::npos) << fw->message();
  EXPECT_EQ(joints.power(), hal::JointPower::kDisabled);  // never enabled
  EXPECT_EQ(fw->ticks(), 0u);
  EXPECT_TRUE(fw->realtimeStatus().refused);

  hal::NullJoints joints2;
  EXPECT_EQ(runHold(&p, false, &fw, &joints2), 0);  // warned, ran, done
  EXPECT_GT(fw->ticks(), 0u);
  EXPECT_NE(std::string(fw->realtimeStatus().text).find("warning: mlockall refused: test"), std::string::npos);
}

TEST(BoardConfigRealtime, CpuAffinityRealtimeRequiredAndTheCanSetUp) {
  const std::string good = readFile("board/irb2000/board.json");
  ASSERT_FALSE(good.empty()) << "run from the repository root";
  hal::BoardConfig c;
  std::string err;
  ASSERT_TRUE(io::parseBoardConfig(good, "irb", irb2000Limits(), &c, &err)) << err;
  EXPECT_TRUE(c.realtime_required);
  EXPECT_EQ(c.cpu_affinity, 0x2u);
  EXPECT_EQ(c.joints.bitrate, 1000000);
  EXPECT_EQ(c.joints.txqueuelen, 64);
  EXPECT_EQ(c.joints.restart_ms, 100);
  const RealtimeRequest req = realtimeRequest(c);
  EXPECT_TRUE(req.enabled && req.required);
  EXPECT_EQ(req.cpus, 0x2u);

  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  ASSERT_TRUE(io::parseBoardConfig(with("\"cpu_affinity\": [1]", "\"cpu_affinity\": [3, 1, 63]"), "f", irb2000Limits(), &c, &err));
  EXPECT_EQ(c.cpu_affinity, (1ull << 63) | 0xAu);
  const char* expected = "f: cpu_affinity: expected a non-empty array of different CPU numbers in [0, 63]";
  for (const char* bad : {"[]", "[64]", "[1, 1]", "[-1]", "1", "[\"1\"]"}) {
    EXPECT_FALSE(io::parseBoardConfig(with("\"cpu_affinity\": [1]", std::string("\"cpu_affinity\": ") + bad), "f",
                                       irb2000Limits(), &c, &err)) << bad;
    EXPECT_EQ(err.rfind(expected, 0), 0u) << bad << ": " << err;
  }
  EXPECT_FALSE(io::parseBoardConfig(with("\"realtime_required\": true", "\"realtime_required\": 1"), "f", irb2000Limits(), &c, &err));
  EXPECT_EQ(err.rfind("f: realtime_required: expected true or false", 0), 0u) << err;
  EXPECT_FALSE(io::parseBoardConfig(with("\"bitrate\": 1000000", "\"bitrate\": 2000000"), "f", irb2000Limits(), &c, &err));
  EXPECT_EQ(err.rfind("f: joints.bitrate: expected an integer in [10000, 1e+06]", 0), 0u) << err;
  EXPECT_FALSE(io::parseBoardConfig(with("\"txqueuelen\": 64", "\"txqueuelen\": 0"), "f", irb2000Limits(), &c, &err));
  EXPECT_EQ(err.rfind("f: joints.txqueuelen: expected an integer in [1, 10000]", 0), 0u) << err;
}

}  // namespace
}  // namespace vgfc::firmware
