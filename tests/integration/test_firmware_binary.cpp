// The firmware binaries as a user runs them (docs/firmware.md): build/irb2000/vgfc on a machine
// without the cell's devices exits 3 naming them; build/sim/vgfc runs the hold mission end to
// end, deterministically, answers its console on stdio and on a pty, and exits 2 on bad input.
// `make test` builds both binaries before it runs this.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fcntl.h>
#include <functional>
#include <fstream>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>
#include <vector>

#include "base/version.hpp"

extern char** environ;

namespace {

using vgfc::architecture;
using vgfc::version;

struct Result {
  bool exited = false;
  int code = -1;
  int signal = 0;
  std::string out, err;
};

// Runs the binary with the given stdin, collecting stdout and stderr; kills it after timeout_s.
// on_stderr, if set, sees stderr as it arrives, and the process (for the pty and signal tests).
Result run(const std::vector<std::string>& args, const std::string& input = "", double timeout_s = 30,
           const std::function<void(const std::string&, pid_t)>& on_stderr = nullptr) {
  Result r;
  int in[2], out[2], err[2];
  if (pipe(in) || pipe(out) || pipe(err)) return r;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  for (int fd : {in[1], out[0], err[0], in[0], out[1], err[1]}) posix_spawn_file_actions_addclose(&fa, fd);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(in[0]);
  close(out[1]);
  close(err[1]);
  if (rc != 0) {
    r.err = "cannot start " + args[0];
    return r;
  }
  if (!input.empty()) (void)!write(in[1], input.data(), input.size());
  close(in[1]);
  const auto start = std::chrono::steady_clock::now();
  bool out_open = true, err_open = true;
  while (out_open || err_open) {
    pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
    poll(fds, 2, 100);
    char buf[4096];
    if (out_open && (fds[0].revents & (POLLIN | POLLHUP))) {
      const ssize_t n = read(out[0], buf, sizeof buf);
      if (n > 0) r.out.append(buf, static_cast<std::size_t>(n));
      else out_open = false;
    }
    if (err_open && (fds[1].revents & (POLLIN | POLLHUP))) {
      const ssize_t n = read(err[0], buf, sizeof buf);
      if (n > 0) {
        r.err.append(buf, static_cast<std::size_t>(n));
        if (on_stderr) on_stderr(r.err, pid);
      } else {
        err_open = false;
      }
    }
    if (std::chrono::steady_clock::now() - start > std::chrono::duration<double>(timeout_s)) {
      kill(pid, SIGKILL);
      break;
    }
  }
  close(out[0]);
  close(err[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exited = WIFEXITED(status);
  r.code = r.exited ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return r;
}

std::string tempDir() {
  char dir[] = "/tmp/vgfc-bin-XXXXXX";
  EXPECT_NE(mkdtemp(dir), nullptr);
  return dir;
}

std::string readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const std::string kSim = "build/sim/vgfc";
const std::string kReal = "build/irb2000/vgfc";

bool built(const std::string& path) {
  if (access(path.c_str(), X_OK) == 0) return true;
  ADD_FAILURE() << path << " is not built (make test builds it; by hand: make all && make BOARD=irb2000)";
  return false;
}

TEST(RealBoard, ExitsThreeNamingTheMissingDevices) {
  if (!built(kReal)) return;
  const Result r = run({kReal});
  ASSERT_TRUE(r.exited) << "killed by signal " << r.signal << "\n" << r.err;
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("CAN interface can0"), std::string::npos) << r.err;
  EXPECT_TRUE(r.err.find("no SocketCAN") != std::string::npos || r.err.find("no such interface") != std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("JR3 force sensor /dev/jr3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("IIDC cameras"), std::string::npos) << r.err;
  // Bad input still comes first.
  EXPECT_EQ(run({kReal, "--console", "tcp"}).code, 2);
  EXPECT_EQ(run({kReal, "--param", "SAFE_FORCE_MAX=0"}).code, 2);
}

TEST(SimBoard, HoldMissionEndToEnd) {
  if (!built(kSim)) return;
  const std::string dir = tempDir();
  const Result r = run({kSim, "--mission", "hold", "--out", dir, "--param", "MIS_HOLD_S=0.5"});
  ASSERT_TRUE(r.exited) << r.err;
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("phase running"), std::string::npos) << r.err;
  const std::string s = readAll(dir + "/summary.json");
  EXPECT_NE(s.find("\"ok\": true"), std::string::npos) << s;
  EXPECT_NE(s.find("\"heap_allocs_after_seal\": 0"), std::string::npos) << s;
  EXPECT_NE(s.find("\"fault\": null"), std::string::npos) << s;
  const std::string csv = readAll(dir + "/telemetry.csv");
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 125);
}

TEST(SimBoard, DeterministicAndTrapFpClean) {
  if (!built(kSim)) return;
  std::string csv[3];
  const char* seeds[] = {"3", "3", "4"};
  for (int i = 0; i < 3; ++i) {
    const std::string dir = tempDir();
    const Result r = run({kSim, "--mission", "hold", "--out", dir, "--seed", seeds[i], "--trap-fp", "--quiet", "--param", "MIS_HOLD_S=0.5"});
    ASSERT_EQ(r.code, 0) << r.err;
    csv[i] = readAll(dir + "/telemetry.csv");
  }
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_NE(csv[0], csv[2]);
}

TEST(SimBoard, BadInputExitsTwo) {
  if (!built(kSim)) return;
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const Case cases[] = {
      {{kSim, "--frobnicate"}, "unknown option '--frobnicate'"},
      {{kSim, "--seed", "x"}, "--seed: expected an integer from 0 to 9007199254740992"},
      {{kSim, "--mission", "juggle"}, "unknown mission 'juggle'"},
      {{kSim, "--param", "SAFE_FORCE_MAX=5000"}, "SAFE_FORCE_MAX=5000: out of range [1, 1000]"},
      {{kSim, "--board", "/nonexistent.json"}, "/nonexistent.json: cannot open for reading"},
      {{kSim, "--param", "SAFE_WS_XMIN=2.5"}, "the parameters break SAFE_WS_XMIN < SAFE_WS_XMAX (SAFE_WS_XMIN 2.5, SAFE_WS_XMAX 2)"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args[1];
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  const Result help = run({kSim, "--help"});
  EXPECT_EQ(help.code, 0);
  for (const char* option : {"--mission", "--board", "--check-realtime", "--version", "Exit status:"})
    EXPECT_NE(help.out.find(option), std::string::npos) << option;
  // The binary's version is the build's (the package's), with its board and architecture.
  const Result v = run({kSim, "--version"});
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out, std::string("vgfc ") + version() + " (board sim, " + architecture() + ")\n");
}

TEST(SimBoard, ConsoleOnStdio) {
  if (!built(kSim)) return;
  const std::string script =
      "version\nstatus\njoints\nwrench\nfeatures\nplane\nperf\nperf reset\nparam list\nparam get SAFE_FORCE_MAX\n"
      "param set SAFE_FORCE_MAX 5000\nparam set SAFE_FORCE_MAX 45\nfrobnicate\n" +
      std::string(300, 'z') + "\n\x01\x02\xff\nmission stop\nmission stop\nreset\nhelp\n";
  const Result r = run({kSim, "--mission", "hold", "--console", "stdio", "--param", "MIS_HOLD_S=30", "--max-time", "20"}, script);
  ASSERT_TRUE(r.exited) << r.err;
  EXPECT_EQ(r.code, 1) << r.err;  // stopped from the console before the mission was done
  EXPECT_NE(r.out.find(std::string("vgfc ") + version() + " (" + architecture() + ") board sim\nok\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("error: SAFE_FORCE_MAX: 5000 is out of range [1, 1000]\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SAFE_FORCE_MAX   45 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("error: unknown command 'frobnicate' (try help)\n"), std::string::npos);
  EXPECT_NE(r.out.find("error: line too long"), std::string::npos);
  EXPECT_NE(r.out.find("error: the line holds bytes that are not printable ASCII\n"), std::string::npos);
  EXPECT_NE(r.out.find("stopping\nok\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("error: no mission is running"), std::string::npos) << r.out;
  int oks = 0, errors = 0;
  std::istringstream lines(r.out);
  for (std::string l; std::getline(lines, l);) {
    oks += l == "ok";
    errors += l.rfind("error: ", 0) == 0;
  }
  EXPECT_EQ(oks + errors, 19) << r.out;  // one reply per non-empty line
  EXPECT_EQ(errors, 5) << r.out;
}

TEST(SimBoard, ConsoleOnAPty) {
  if (!built(kSim)) return;
  std::string replies;
  bool sent = false;
  const Result r = run({kSim, "--mission", "hold", "--console", "pty", "--param", "MIS_HOLD_S=30", "--max-time", "3"}, "", 20,
                       [&](const std::string& err, pid_t) {
                         if (sent) return;
                         const std::size_t p = err.find("console on ");
                         if (p == std::string::npos || err.find('\n', p) == std::string::npos) return;
                         const std::string path = err.substr(p + 11, err.find('\n', p) - p - 11);
                         const int fd = open(path.c_str(), O_RDWR | O_NOCTTY);
                         if (fd < 0) return;
                         termios t{};
                         tcgetattr(fd, &t);
                         cfmakeraw(&t);
                         tcsetattr(fd, TCSANOW, &t);
                         sent = true;
                         const std::string cmd = "version\nparam set TLM_DECIMATE 0\nestop\nstatus\n";
                         (void)!write(fd, cmd.data(), cmd.size());
                         const auto start = std::chrono::steady_clock::now();
                         while (replies.find("fault estop_request") == std::string::npos &&
                                std::chrono::steady_clock::now() - start < std::chrono::seconds(5)) {
                           pollfd pfd{fd, POLLIN, 0};
                           if (poll(&pfd, 1, 100) > 0) {
                             char buf[4096];
                             const ssize_t n = read(fd, buf, sizeof buf);
                             if (n > 0) replies.append(buf, static_cast<std::size_t>(n));
                           }
                         }
                         close(fd);
                       });
  ASSERT_TRUE(sent) << r.err;
  EXPECT_EQ(r.code, 4) << r.err;  // the e-stop from the console
  // A pty is a terminal: the console echoes the lines and ends its own with CR LF.
  const std::string version_line = std::string("vgfc ") + version() + " (" + architecture() + ") board sim";
  EXPECT_NE(replies.find("version\r\n" + version_line + "\r\nok\r\n"), std::string::npos) << replies;
  for (std::size_t p = replies.find("\r\n"); p != std::string::npos; p = replies.find("\r\n", p)) replies.erase(p, 1);
  EXPECT_NE(replies.find(version_line + "\nok\n"), std::string::npos) << replies;
  EXPECT_NE(replies.find("error: TLM_DECIMATE: 0 is out of range [1, 1000]\n"), std::string::npos) << replies;
  EXPECT_NE(replies.find("e-stop tripped\nok\n"), std::string::npos) << replies;
  EXPECT_NE(replies.find("fault estop_request (estop)"), std::string::npos) << replies;
}

// systemctl stop: SIGTERM while the mission runs is the controlled stop (the ramp to rest, the
// drives off), then the run ends although a console is still open: exit 5, outcome "stopped".
// ^C (SIGINT) is the same; a signal before the drives are enabled only disables them.
TEST(SimBoard, SigtermIsTheControlledStop) {
  if (!built(kSim)) return;
  for (const int sig : {SIGTERM, SIGINT}) {
    const std::string dir = tempDir();
    bool sent = false;
    const auto start = std::chrono::steady_clock::now();
    const Result r = run({kSim, "--mission", "hold", "--console", "pty", "--out", dir, "--param", "MIS_HOLD_S=30",
                          "--max-time", "20"},
                         "", 25, [&](const std::string& err, pid_t pid) {
                           if (!sent && err.find("phase running") != std::string::npos) sent = kill(pid, sig) == 0;
                         });
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
    ASSERT_TRUE(sent) << r.err;
    ASSERT_TRUE(r.exited) << name << " killed it: signal " << r.signal << "\n" << r.err;
    EXPECT_EQ(r.code, 5) << r.err;
    EXPECT_LT(wall_s, 10.0) << "the run went on after " << name << "\n" << r.err;
    EXPECT_NE(r.err.find("fault stop_requested: " + name + " received"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("phase stopping"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(exit 5)"), std::string::npos) << r.err;
    const std::string s = readAll(dir + "/summary.json");
    EXPECT_NE(s.find("\"outcome\": \"stopped\""), std::string::npos) << s;
    EXPECT_NE(s.find("\"exit_code\": 5"), std::string::npos) << s;
    EXPECT_NE(s.find("\"kind\": \"stop_requested\""), std::string::npos) << s;  // the supervisor's stop fault
  }
}

}  // namespace
