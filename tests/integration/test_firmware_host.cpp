// The firmware as a citizen of its machine (docs/firmware.md, exit codes and run directories):
// real signals to the real binary (SIGINT, SIGTERM, SIGHUP: a controlled stop, summary.json,
// exit 5; a second one: the drives' quick stop, still the summary), SIGPIPE (stderr into a
// pipe whose reader left, a console whose reader left), a full disk (a small tmpfs in a mount
// namespace of its own: telemetry kept to its last whole row, ok false, exit 1; a summary
// that cannot be written: exit 1, no temporary left), and run directories (an earlier run's
// directory refused unless --force, which empties it; a second process refused naming the
// first one's pid). `make test` builds build/sim/vgfc before it runs this.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "robot/irb2000.hpp"
#include "support/process.hpp"

namespace vgfc::test {
namespace {

namespace fs = std::filesystem;

const std::string kSim = "build/sim/vgfc";

std::string readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

struct TempDirs {
  std::vector<std::string> dirs;
  ~TempDirs() {
    for (const std::string& d : dirs) {
      std::error_code ec;
      fs::remove_all(d, ec);
    }
  }
};
TempDirs g_temp;

std::string tempDir() {
  char dir[] = "/tmp/vgfc-host-XXXXXX";
  EXPECT_NE(mkdtemp(dir), nullptr);
  g_temp.dirs.emplace_back(dir);
  return dir;
}

bool built() {
  if (access(kSim.c_str(), X_OK) == 0) return true;
  ADD_FAILURE() << kSim << " is not built (make all)";
  return false;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Every file the run left, by name.
std::vector<std::string> filesOf(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The columns of telemetry.csv's rows: every row whole (as many fields as the header).
void expectWholeRows(const std::string& csv, std::size_t* rows) {
  std::istringstream in(csv);
  std::string line;
  std::size_t header_fields = 0;
  *rows = 0;
  while (std::getline(in, line)) {
    const std::size_t fields = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    if (header_fields == 0) header_fields = fields;
    else if (fields == header_fields) ++*rows;
    else ADD_FAILURE() << "a cut row: " << line.substr(0, 80);
  }
  EXPECT_TRUE(csv.empty() || csv.back() == '\n') << "the file ends inside a row";
}

// A finished run's directory: summary.json and telemetry.csv (and what the board and a fault
// report add), nothing temporary, no lock.
void expectFinished(const std::string& dir) {
  const std::vector<std::string> files = filesOf(dir);
  for (const char* name : {"summary.json", "telemetry.csv"})
    EXPECT_NE(std::find(files.begin(), files.end(), name), files.end()) << name;
  for (const std::string& f : files) {
    EXPECT_FALSE(f.size() > 4 && f.substr(f.size() - 4) == ".tmp") << f;
    EXPECT_NE(f, "vgfc.lock");
  }
}

// The run: a long hold (or a draw) on wall-clock time, the signal sent once the mission runs.
ProcessResult runAndSignal(const std::vector<std::string>& args, int sig, int count, double after_running_s) {
  Process p;
  p.args = args;
  p.timeout_s = 60;
  bool sent = false;
  std::chrono::steady_clock::time_point running_at{};
  p.on_output = [&](pid_t, const std::string&, const std::string& err) {
    if (running_at == std::chrono::steady_clock::time_point{} && contains(err, "phase running"))
      running_at = std::chrono::steady_clock::now();
  };
  p.on_tick = [&](pid_t pid, double) {
    if (sent || running_at == std::chrono::steady_clock::time_point{}) return;
    if (std::chrono::steady_clock::now() - running_at < std::chrono::duration<double>(after_running_s)) return;
    for (int i = 0; i < count; ++i) {
      kill(pid, sig);
      if (i + 1 < count) std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
    sent = true;
  };
  ProcessResult r = run(p);
  EXPECT_TRUE(sent) << "the mission never ran: " << r.err;
  return r;
}

void expectStoppedRun(const ProcessResult& r, const std::string& dir, const char* sig_name) {
  EXPECT_TRUE(r.exited) << "killed by signal " << r.signal << "\n" << r.err;
  EXPECT_EQ(r.code, 5) << r.err;
  ASSERT_TRUE(fs::exists(dir + "/summary.json")) << r.err;
  const nlohmann::json s = nlohmann::json::parse(readAll(dir + "/summary.json"));
  EXPECT_EQ(s["ok"], false);
  EXPECT_EQ(s["exit_code"], 5);
  EXPECT_EQ(s["outcome"], "stopped");
  ASSERT_TRUE(s["fault"].is_object());
  EXPECT_EQ(s["fault"]["kind"], "stop_requested");
  EXPECT_TRUE(contains(s["fault"]["detail"].get<std::string>(), sig_name)) << s["fault"];
  EXPECT_EQ(s["loop"]["heap_allocs_after_seal"], 0);
  // Telemetry flushed under its name, nothing temporary, the lock released.
  expectFinished(dir);
  std::size_t rows = 0;
  expectWholeRows(readAll(dir + "/telemetry.csv"), &rows);
  EXPECT_EQ(rows, s["loop"]["telemetry_rows"].get<std::size_t>());
  EXPECT_TRUE(contains(r.err, "phase stopped")) << r.err;
}

TEST(Signals, IntTermAndHupStopTheHoldMissionWithItsSummary) {
  if (!built()) return;
  const struct {
    int sig;
    const char* name;
  } cases[] = {{SIGINT, "SIGINT"}, {SIGTERM, "SIGTERM"}, {SIGHUP, "SIGHUP"}};
  for (const auto& c : cases) {
    const std::string dir = tempDir() + "/run";
    const ProcessResult r =
        runAndSignal({kSim, "--mission", "hold", "--param", "MIS_HOLD_S=60", "--realtime", "--out", dir}, c.sig, 1, 0.3);
    expectStoppedRun(r, dir, c.name);
    EXPECT_LT(r.seconds, 15.0) << c.name;
  }
}

TEST(Signals, ADrawRunStopsSmoothlyAndASecondSignalQuickStops) {
  if (!built()) return;
  for (const int count : {1, 2}) {
    const std::string dir = tempDir() + "/run";
    const ProcessResult r = runAndSignal({kSim, "--mission", "draw", "--calib", "tests/scenes/calib_thesis.json",
                                          "--realtime", "--trap-fp", "--out", dir},
                                         SIGTERM, count, 1.5);
    expectStoppedRun(r, dir, "SIGTERM");
    EXPECT_EQ(contains(r.err, "SIGTERM again: quick stop"), count == 2) << r.err;
  }
}

// The columns of telemetry.csv by name, every row.
std::map<std::string, std::vector<double>> columnsOf(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, cell;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> cols;
  std::getline(in, line);
  for (std::istringstream h(line); std::getline(h, cell, ',');) names.push_back(cell);
  while (std::getline(in, line)) {
    std::istringstream r(line);
    for (std::size_t i = 0; i < names.size() && std::getline(r, cell, ','); ++i) cols[names[i]].push_back(std::strtod(cell.c_str(), nullptr));
  }
  return cols;
}

// SIGTERM while the pen presses on the board: the pen is lifted off along the mission's own
// retract (the phases' safe exit) before the ramp to rest; the set-point never jumps (no step
// beyond what the supervisor's speed limit allows in one tick).
TEST(Signals, ASignalDuringContactLiftsThePenOffTheBoardFirst) {
  if (!built()) return;
  const std::string dir = tempDir() + "/run";
  const ProcessResult r = [&] {
    Process p;
    p.args = {kSim, "--mission", "draw", "--calib", "tests/scenes/calib_thesis.json", "--realtime", "--trap-fp",
              "--out", dir};
    p.timeout_s = 90;
    bool sent = false;
    p.on_output = [&](pid_t pid, const std::string&, const std::string& err) {
      if (sent || !contains(err, "phase running (draw)")) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(800));  // well inside the contact
      kill(pid, SIGTERM);
      sent = true;
    };
    ProcessResult res = run(p);
    EXPECT_TRUE(sent) << "the draw never reached contact: " << res.err;
    return res;
  }();
  expectStoppedRun(r, dir, "SIGTERM");
  EXPECT_TRUE(contains(r.err, "the mission brings its tool clear first")) << r.err;
  EXPECT_TRUE(contains(r.err, "the mission's tool is clear: ramping to rest")) << r.err;
  const auto cols = columnsOf(readAll(dir + "/telemetry.csv"));
  const std::vector<double>& t = cols.at("t_s");
  const std::vector<double>& phase = cols.at("phase");
  ASSERT_GT(t.size(), 100u);
  std::size_t stop_row = 0;
  while (stop_row < phase.size() && phase[stop_row] != 4) ++stop_row;  // firmware::Phase::kStopping
  ASSERT_LT(stop_row, phase.size());
  ASSERT_GT(stop_row, 50u);
  // The simulator's true contact force (true_force.csv, t_s,true_force_n): the reference when
  // the signal came, none from the end of the retract to the end of the run.
  std::istringstream truth(readAll(dir + "/true_force.csv"));
  std::string line;
  std::getline(truth, line);
  double at_signal = -1.0, last_contact_s = -1.0, end_s = 0.0;
  while (std::getline(truth, line)) {
    double ts = 0.0, f = 0.0;
    if (std::sscanf(line.c_str(), "%lf,%lf", &ts, &f) != 2) continue;
    if (ts <= t[stop_row]) at_signal = f;
    if (f > 0.0) last_contact_s = ts;
    end_s = ts;
  }
  EXPECT_GT(at_signal, 1.0) << "not in contact when the signal came";
  EXPECT_GT(last_contact_s, t[stop_row]);
  EXPECT_LT(last_contact_s, t[stop_row] + 2.0) << "the pen was not lifted off the board";
  EXPECT_GT(end_s - last_contact_s, 0.2) << "the run ended as the pen left the board";
  // No jump: every joint's set-point step within SAFE_SPEED_SCALE (0.5) of its speed limit.
  const JointLimits limits = irb2000Limits();
  for (int j = 0; j < 6; ++j) {
    const std::vector<double>& q = cols.at("qcmd" + std::to_string(j + 1) + "_rad");
    double worst = 0.0;
    for (std::size_t i = stop_row; i < q.size(); ++i) worst = std::max(worst, std::fabs(q[i] - q[i - 1]) / (t[i] - t[i - 1]));
    EXPECT_LE(worst, 0.5 * limits.max_speed_rad_s[j] + 1e-9) << "joint " << j + 1;
  }
}

TEST(Sigpipe, StderrIntoAClosedPipeIsNotFatal) {
  if (!built()) return;
  const std::string dir = tempDir() + "/run";
  // `vgfc ... 2>&1 | head -c 1`: head leaves after one byte, the progress lines hit a closed pipe.
  const std::string cmd = "bash -c '" + kSim + " --mission hold --param MIS_HOLD_S=3 --out " + dir +
                          " 2>&1 | head -c 1 >/dev/null; exit ${PIPESTATUS[0]}'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const nlohmann::json s = nlohmann::json::parse(readAll(dir + "/summary.json"));
  EXPECT_EQ(s["ok"], true);
}

TEST(Sigpipe, AConsoleWhoseReaderLeftIsNotFatal) {
  if (!built()) return;
  // The console's stdout is a pipe nobody reads any more; its replies fail with EPIPE.
  const std::string dir = tempDir() + "/run";
  const std::string cmd = "(printf 'status\\nhelp\\nversion\\n'; sleep 1) | " + kSim +
                          " --console stdio --mission hold --param MIS_HOLD_S=0.5 --out " + dir +
                          " 2>" + dir + ".err | true";
  const int status = std::system(("bash -c 'set -o pipefail; " + cmd + "; exit ${PIPESTATUS[1]}'").c_str());
  ASSERT_TRUE(WIFEXITED(status)) << readAll(dir + ".err");
  EXPECT_EQ(WEXITSTATUS(status), 0) << readAll(dir + ".err");
  EXPECT_EQ(nlohmann::json::parse(readAll(dir + "/summary.json"))["ok"], true);
}

// Runs the binary with --out on a tmpfs of the given options, in a mount namespace of its own
// (unshare: root, or unprivileged user namespaces). Returns false if that cannot be done here.
bool runOnTmpfs(const std::string& options, const std::string& args, const std::string& mnt, int* code,
                std::string* err) {
  fs::create_directories(mnt);
  const std::string script = "mount -t tmpfs -o " + options + " tmpfs " + mnt + " || exit 99; " + kSim + " " + args +
                             " --out " + mnt + "/run 2>" + mnt + ".err; rc=$?; cp -a " + mnt + "/. " + mnt +
                             ".copy/ 2>/dev/null; exit $rc";
  fs::create_directories(mnt + ".copy");
  const int status = std::system(("unshare -rm sh -c '" + script + "' 2>/dev/null").c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) == 99) return false;
  *code = WEXITSTATUS(status);
  *err = readAll(mnt + ".err");
  return true;
}

TEST(FullDisk, TelemetryIsKeptToItsLastWholeRowAndTheRunFails) {
  if (!built()) return;
  const std::string base = tempDir();
  int code = 0;
  std::string err;
  // About 90 KB of telemetry per simulated second: 384 KiB fill in about four.
  if (!runOnTmpfs("size=384k", "--mission hold --param MIS_HOLD_S=20 --quiet", base + "/mnt", &code, &err))
    GTEST_SKIP() << "no mount namespace here (unshare -rm); the full-disk case needs one";
  EXPECT_EQ(code, 1) << err;
  EXPECT_TRUE(contains(err, "telemetry_lost")) << err;
  const std::string run = base + "/mnt.copy/run";
  EXPECT_FALSE(fs::exists(run + "/telemetry.csv.tmp"));
  EXPECT_FALSE(fs::exists(run + "/summary.json.tmp"));
  ASSERT_TRUE(fs::exists(run + "/telemetry.csv")) << err;
  std::size_t rows = 0;
  expectWholeRows(readAll(run + "/telemetry.csv"), &rows);
  EXPECT_GT(rows, 100u);
  // The cut freed the tail of the failed write: room for the summary, which says why.
  if (fs::exists(run + "/summary.json")) {
    const nlohmann::json s = nlohmann::json::parse(readAll(run + "/summary.json"));
    EXPECT_EQ(s["ok"], false);
    EXPECT_EQ(s["exit_code"], 1);
    EXPECT_EQ(s["fault"]["kind"], "telemetry_lost") << s["fault"];
    EXPECT_LT(s["sim_time_s"].get<double>(), 19.0);  // it stopped the run
  }
}

TEST(FullDisk, ASummaryThatCannotBeWrittenFailsTheRunAndLeavesNoTemporary) {
  if (!built()) return;
  const std::string base = tempDir();
  int code = 0;
  std::string err;
  // Inodes for the directories, the lock and telemetry.csv only: summary.json.tmp cannot be made.
  if (!runOnTmpfs("size=4m,nr_inodes=4", "--mission hold --param MIS_HOLD_S=1 --quiet", base + "/mnt", &code, &err))
    GTEST_SKIP() << "no mount namespace here (unshare -rm); the full-disk case needs one";
  EXPECT_EQ(code, 1) << err;
  EXPECT_TRUE(contains(err, "telemetry_lost")) << err;
  EXPECT_TRUE(contains(err, "summary.json")) << err;
  const std::string run = base + "/mnt.copy/run";
  EXPECT_TRUE(fs::exists(run + "/telemetry.csv")) << err;
  EXPECT_FALSE(fs::exists(run + "/summary.json"));
  EXPECT_FALSE(fs::exists(run + "/summary.json.tmp"));
}

TEST(BoundedTelemetry, TheSizeLimitThinsTheRowsAndKeepsTheWholeRun) {
  if (!built()) return;
  const std::string dir = tempDir() + "/run";
  Process p;
  // 30 s at 250 Hz is about 2.7 MB of rows; the limit is 1 MiB.
  p.args = {kSim, "--mission", "hold", "--param", "MIS_HOLD_S=30", "--param", "TLM_MAX_MB=1", "--quiet", "--out", dir};
  p.timeout_s = 120;
  const ProcessResult r = run(p);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(readAll(dir + "/summary.json"));
  const std::string csv = readAll(dir + "/telemetry.csv");
  EXPECT_LT(csv.size(), std::size_t{1} << 20);
  EXPECT_GT(csv.size(), std::size_t{1} << 19);
  EXPECT_GE(s["loop"]["telemetry_keep_every"].get<int>(), 2);
  std::size_t rows = 0;
  expectWholeRows(csv, &rows);
  EXPECT_EQ(rows, s["loop"]["telemetry_rows"].get<std::size_t>());
  // Thinned, not cut: the last row is from the end of the run.
  const std::size_t last = csv.rfind('\n', csv.size() - 2) + 1;
  EXPECT_GT(std::strtod(csv.c_str() + last, nullptr), s["sim_time_s"].get<double>() - 1.0);
}

TEST(RunDirectory, AnEarlierRunIsRefusedUnlessForceEmptiesIt) {
  if (!built()) return;
  const std::string dir = tempDir() + "/run";
  Process first;
  first.args = {kSim, "--mission", "hold", "--param", "MIS_HOLD_S=0.5", "--quiet", "--out", dir};
  ASSERT_EQ(run(first).code, 0);
  expectFinished(dir);
  // A stale report beside it, as a faulted earlier run leaves.
  std::ofstream(dir + "/fault_records.csv") << "stale\n";
  const std::string before = readAll(dir + "/summary.json");
  ProcessResult r = run(first);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "--out " + dir + ": holds an earlier run (board.pgm, fault_records.csv, summary.json, "))
      << r.err;
  EXPECT_TRUE(contains(r.err, "--force")) << r.err;
  EXPECT_EQ(readAll(dir + "/summary.json"), before);  // nothing touched
  EXPECT_FALSE(fs::exists(dir + "/vgfc.lock"));
  Process forced = first;
  forced.args.push_back("--force");
  r = run(forced);
  EXPECT_EQ(r.code, 0) << r.err;
  expectFinished(dir);
  EXPECT_FALSE(fs::exists(dir + "/fault_records.csv"));  // the stale report is gone
}

// A run refused after its directory was claimed, before its loop: summary.json says why,
// naming the file and the reason, and nothing else of a run is there.
TEST(RunDirectory, ARunRefusedBeforeItsLoopLeavesASummarySayingWhy) {
  if (!built()) return;
  const std::string tmp = tempDir();
  const std::string board_file = tmp + "/board.json", calib_file = tmp + "/calib.json";
  std::ofstream(board_file) << R"({"name": "sim", "rate_hz": 250, "rate_hz_typo": 1})";
  std::ofstream(calib_file) << R"({"K1": [[1e400, 0, 0], [0, 1, 0], [0, 0, 1]]})";
  struct Case {
    std::vector<std::string> args;
    std::string detail;  // what the fault's detail must name
  };
  const std::vector<Case> cases = {
      {{"--board", board_file}, board_file},
      {{"--mission", "draw", "--calib", calib_file}, calib_file + ": K1[0][0]"},
      {{"--param", "SAFE_WS_XMIN=2.5"}, "SAFE_WS_XMIN < SAFE_WS_XMAX"},
  };
  for (const Case& c : cases) {
    const std::string dir = tmp + "/run" + std::to_string(&c - cases.data());
    Process p;
    p.args = {kSim, "--quiet", "--out", dir};
    p.args.insert(p.args.end(), c.args.begin(), c.args.end());
    const ProcessResult r = run(p);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, c.detail)) << r.err;
    EXPECT_EQ(filesOf(dir), std::vector<std::string>{"summary.json"});  // no lock, no temporary, no telemetry
    nlohmann::json s;
    ASSERT_NO_THROW(s = nlohmann::json::parse(readAll(dir + "/summary.json"))) << dir;
    EXPECT_EQ(s["ok"], false);
    EXPECT_EQ(s["outcome"], "refused");
    EXPECT_EQ(s["exit_code"], 2);
    EXPECT_EQ(s["fault"]["kind"], "bad_input");
    const std::string detail = s["fault"]["detail"].get<std::string>();
    EXPECT_TRUE(contains(detail, c.detail)) << detail;
    EXPECT_TRUE(contains(r.err, detail)) << r.err;  // the same words as on stderr
  }
  // A directory that was not claimed (an earlier run's) gets no summary of the refusal.
  const std::string earlier = tmp + "/run0";
  const std::string before = readAll(earlier + "/summary.json");
  Process p;
  p.args = {kSim, "--quiet", "--out", earlier, "--board", board_file};
  EXPECT_EQ(run(p).code, 2);
  EXPECT_EQ(readAll(earlier + "/summary.json"), before);
}

TEST(RunDirectory, ASecondProcessIsRefusedNamingTheFirst) {
  if (!built()) return;
  const std::string dir = tempDir() + "/run";
  Process p;
  p.args = {kSim, "--mission", "hold", "--param", "MIS_HOLD_S=60", "--realtime", "--out", dir};
  p.timeout_s = 60;
  ProcessResult second;
  bool tried = false;
  pid_t first_pid = 0;
  p.on_output = [&](pid_t pid, const std::string&, const std::string& err) {
    if (tried || !contains(err, "phase running")) return;
    tried = true;
    first_pid = pid;
    Process q;
    q.args = {kSim, "--mission", "hold", "--param", "MIS_HOLD_S=1", "--quiet", "--out", dir, "--force"};
    second = run(q);
    kill(pid, SIGTERM);
  };
  const ProcessResult first = run(p);
  ASSERT_TRUE(tried) << first.err;
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_TRUE(contains(second.err, "in use by another run (process " + std::to_string(first_pid) + ", " + dir +
                                       "/vgfc.lock)"))
      << second.err;
  // The first run never saw the second: its files whole, its stop its own.
  expectStoppedRun(first, dir, "SIGTERM");
}

}  // namespace
}  // namespace vgfc::test
