// The GenICam backend against a real GigE Vision stack: Aravis' device emulator
// (arv-fake-gv-camera-0.8, GVCP control and GVSP streaming over UDP) on 127.0.0.1, driven through
// hal/aravis in-process and through build/tools/vgfc-camera and build/irb2000/vgfc as a user runs
// them. Checked: discovery, the emulator's test pattern pixel by pixel, the timestamps against
// the emulator's own clock, rate, drops (also with packets lost), the software and hardware
// triggers, a camera that is absent or taken by another process, and the emulator killed, or
// killed and restarted, mid-grab: the loss is reported, the tool exits non-zero within 2 s and
// nothing hangs. The grab loop allocates nothing (the heap is sealed around it).
//
// The test runs in a network namespace of its own (a private loopback, where the emulator's
// fixed GVCP port cannot meet another run's emulator, and discovery sees no other interface).
// Where namespaces are not allowed it uses the host's loopback under a lock; it skips, saying
// why, only when the emulator cannot bind the loopback.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <net/if.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "base/heap.hpp"
#include "hal/aravis/aravis_camera.hpp"
#include "hal/platform.hpp"
#include "hal/posix/posix_platform.hpp"
#include "io/frame_sequence.hpp"
#include "io/pgm.hpp"
#include "support/child_process.hpp"

namespace vgfc {
namespace {

using test::ChildProcess;
using test::ChildResult;
using test::monotonicSeconds;

const char* const kEmulator = "arv-fake-gv-camera-0.8";
const std::string kTool = "build/tools/vgfc-camera";
const std::string kRealBoard = "build/irb2000/vgfc";
constexpr double kFps = 60.0;      // in-process grabs: as fast as a loaded machine keeps up with
constexpr double kToolFps = 60.0;  // the tool's 100 frames at this rate (--fps): 1.7 s

// ---- the network ------------------------------------------------------------------------------

std::string g_network;  // how the test reaches the emulator, for the log
int g_lock_fd = -1;

bool writeFile(const char* path, const std::string& text) {
  const int fd = open(path, O_WRONLY);
  if (fd < 0) return false;
  const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  return ok;
}

bool loopbackUp() {
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  if (s < 0) return false;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, "lo", IFNAMSIZ - 1);
  bool ok = ioctl(s, SIOCGIFFLAGS, &ifr) == 0;
  ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
  ok = ok && ioctl(s, SIOCSIFFLAGS, &ifr) == 0;
  close(s);
  return ok;
}

// Before any thread exists: a private network namespace (with a user namespace when not root),
// else the host's loopback, taken by one run at a time.
void chooseNetwork() {
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  const bool isolated =
      uid == 0 ? unshare(CLONE_NEWNET) == 0
               : unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0 && writeFile("/proc/self/setgroups", "deny") &&
                     writeFile("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1") &&
                     writeFile("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1");
  if (isolated && loopbackUp()) {
    g_network = "a private network namespace";
    return;
  }
  g_network = std::string("the host's loopback (no private network namespace: ") + std::strerror(errno) + ")";
  g_lock_fd = open("/tmp/vgfc-aravis-emulator.lock", O_RDWR | O_CREAT, 0666);
  if (g_lock_fd >= 0) flock(g_lock_fd, LOCK_EX);
}

// True when something in this network namespace listens on UDP 127.0.0.1:3956 (GVCP).
bool gvcpPortBound() {
  std::ifstream f("/proc/net/udp");
  std::string line;
  while (std::getline(f, line))
    if (line.find(" 0100007F:0F74 ") != std::string::npos) return true;
  return false;
}

// ---- the emulator ------------------------------------------------------------------------------

class Emulator {
 public:
  // Starts it and waits until it listens. False with *why when it cannot bind the loopback.
  bool start(const std::vector<std::string>& extra, std::string* why) {
    if (gvcpPortBound()) {
      *why = "127.0.0.1:3956 (GVCP) is already taken by another GigE Vision device or emulator";
      return false;
    }
    std::vector<std::string> args = {kEmulator, "-i", "127.0.0.1"};
    args.insert(args.end(), extra.begin(), extra.end());
    process_ = std::make_unique<ChildProcess>();
    if (!process_->start(args)) {
      *why = std::string("cannot start ") + kEmulator + " (make deps installs aravis-tools)";
      return false;
    }
    const double deadline = monotonicSeconds() + 5.0;
    while (monotonicSeconds() < deadline && process_->running() && !gvcpPortBound()) usleep(10000);
    if (gvcpPortBound() && process_->running()) {
      realtime();
      return true;
    }
    const ChildResult r = process_->wait(0.5);
    *why = std::string(kEmulator) + " could not bind 127.0.0.1 (" + r.out + r.err + ")";
    return false;
  }
  // A camera keeps time on its own hardware; the emulator is a process, so on a loaded machine
  // its threads run at a real-time priority (below the grab's) where the system allows.
  void realtime() {
    sched_param p{};
    p.sched_priority = 60;
    for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(process_->pid()) + "/task"))
      sched_setscheduler(std::stoi(task.path().filename().string()), SCHED_FIFO, &p);
  }
  void kill() {
    if (process_) {
      process_->signal(SIGKILL);
      process_->wait(2.0);
    }
  }
  bool running() { return process_ && process_->running(); }

 private:
  std::unique_ptr<ChildProcess> process_;
};

// ---- helpers -------------------------------------------------------------------------------------

hal::CameraConfig emulatorCamera() {
  hal::CameraConfig c;
  c.backend = hal::CameraBackend::kAravis;
  c.id = "127.0.0.1";
  c.width = 320;
  c.height = 240;
  c.fps = kFps;
  c.exposure_us = 10000;  // with gain 0, the pattern's scale is exactly 1
  c.gain = 0;
  return c;
}

std::string tempDir() {
  char dir[] = "/tmp/vgfc-arv-XXXXXX";
  EXPECT_NE(mkdtemp(dir), nullptr);
  return dir;
}

bool built(const std::string& path) {
  if (access(path.c_str(), X_OK) == 0) return true;
  ADD_FAILURE() << path << " is not built (make test builds it; by hand: make all && make BOARD=irb2000)";
  return false;
}

void sleepSeconds(double s) {
  const timespec d{static_cast<time_t>(s), static_cast<long>((s - std::floor(s)) * 1e9)};
  nanosleep(&d, nullptr);
}

// The emulator's test patterns, as it sends them: Mono8 (x + y + frame) mod 255; Mono16 the
// 16-bit (x + y + frame) mod 65535, most significant byte first, so that read as PFNC's
// little-endian and shifted by 8 it gives the low byte: a ramp of slope 1 mod 256 along a row,
// with one step of 2 where the 16-bit value wraps (at most once in a row).
enum class Pattern { kNone, kMono8Ramp, kMono16LowByte };

long offPattern(const GrayView& im, Pattern p) {
  long off = 0;
  const int corner = im.at(0, 0);
  for (int y = 0; y < im.height; ++y) {
    int wraps = 0;
    for (int x = 0; x < im.width; ++x) {
      if (p == Pattern::kMono8Ramp) off += im.at(x, y) != (corner + x + y) % 255;
      if (p == Pattern::kMono16LowByte && x > 0) {
        const int step = (im.at(x, y) - im.at(x - 1, y) + 256) % 256;
        wraps += step == 2;
        off += (step != 1 && step != 2) || wraps > 1;
      }
    }
  }
  return off;
}

// What grabbing n frames through hal::Camera gave, collected with the heap sealed (nothing may
// allocate in the loop, and gtest's assertions would).
struct Grab {
  int frames = 0;
  std::vector<std::uint32_t> sequence;
  std::vector<hal::TimeNs> stamp;
  std::vector<int> corner;        // pixel (0, 0) of each frame
  long off_pattern = 0;           // pixels not as the emulator's pattern says
  bool error = false;
  double error_after_s = 0;       // from the last frame to kError
  std::uint64_t loop_allocations = 0;
  std::uint64_t library_allocations = 0;
};

// The test's thread at the loop's real-time priority while it grabs, as the firmware's loop on
// the real board (where allowed; on a loaded machine a normal thread misses frames).
struct RealtimeWhileGrabbing {
  RealtimeWhileGrabbing() { granted = hal::PosixPlatform().makeThreadRealtime(hal::kPriorityLoop).granted; }
  ~RealtimeWhileGrabbing() {
    const sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  }
  bool granted = false;
};

Grab grabFrames(hal::Camera& cam, int n, double timeout_s, Pattern pattern) {
  const RealtimeWhileGrabbing realtime;
  Grab g;
  g.sequence.resize(static_cast<std::size_t>(n));
  g.stamp.resize(static_cast<std::size_t>(n));
  g.corner.resize(static_cast<std::size_t>(n));
  const std::uint64_t library_before = heap::libraryAllocations();
  const heap::Probe probe;
  const double deadline = monotonicSeconds() + timeout_s;
  double last = monotonicSeconds();
  heap::seal();
  while (g.frames < n && monotonicSeconds() < deadline) {
    hal::Frame f;
    const hal::CameraStatus s = cam.grab(&f);
    if (s == hal::CameraStatus::kError) {
      g.error = true;
      g.error_after_s = monotonicSeconds() - last;
      break;
    }
    if (s == hal::CameraStatus::kNewFrame) {
      g.off_pattern += offPattern(f.image, pattern);
      const auto i = static_cast<std::size_t>(g.frames++);
      g.sequence[i] = f.sequence;
      g.stamp[i] = f.stamp_ns;
      g.corner[i] = f.image.at(0, 0);
      cam.release();
      last = monotonicSeconds();
    } else {
      const timespec d{0, 1'000'000};
      nanosleep(&d, nullptr);
    }
  }
  heap::unseal();
  g.loop_allocations = probe.count();
  g.library_allocations = heap::libraryAllocations() - library_before;
  g.sequence.resize(static_cast<std::size_t>(g.frames));
  g.stamp.resize(static_cast<std::size_t>(g.frames));
  g.corner.resize(static_cast<std::size_t>(g.frames));
  return g;
}

// The host's CLOCK_REALTIME minus CLOCK_MONOTONIC (ns): the emulator stamps its frames with the
// host's wall clock, so this puts its capture times on the monotonic clock.
std::int64_t realtimeMinusMonotonic() {
  timespec r{}, m{};
  clock_gettime(CLOCK_REALTIME, &r);
  clock_gettime(CLOCK_MONOTONIC, &m);
  return (static_cast<std::int64_t>(r.tv_sec) - m.tv_sec) * 1'000'000'000 + (r.tv_nsec - m.tv_nsec);
}

class AravisEmulator : public ::testing::Test {
 protected:
  void SetUp() override { startEmulator({}); }
  void TearDown() override { emulator_.kill(); }
  void startEmulator(const std::vector<std::string>& extra) {
    std::string why;
    if (!emulator_.start(extra, &why)) {
      if (why.find("could not bind") != std::string::npos || why.find("already taken") != std::string::npos)
        GTEST_SKIP() << "skipped: " << why << " (on " << g_network << ")";
      FAIL() << why;
    }
  }
  Emulator emulator_;
};

// ---- the tests -----------------------------------------------------------------------------------

TEST_F(AravisEmulator, GrabsTheTestPatternOnTheHostClockWithoutAllocating) {
  hal::AravisBus bus;
  hal::AravisCamera cam;
  char err[256];
  ASSERT_TRUE(cam.open(bus, emulatorCamera(), err, sizeof err)) << err;
  EXPECT_NE(cam.description().find("Aravis Fake GV01 at 127.0.0.1"), std::string::npos) << cam.description();
  const Grab g = grabFrames(cam, 60, 10.0, Pattern::kMono8Ramp);
  const hal::AravisStats st = cam.stats();
  const std::int64_t wall_minus_mono = realtimeMinusMonotonic();
  ASSERT_FALSE(g.error) << cam.error();
  ASSERT_EQ(g.frames, 60);
  // The emulator's pattern, (x + y + frame id) mod 255, in every pixel of every frame; its
  // corner follows the block id, so from frame to frame by the sequence step.
  EXPECT_EQ(g.off_pattern, 0);
  std::uint64_t dropped = 0;
  for (int i = 1; i < g.frames; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_GT(g.sequence[k], g.sequence[k - 1]);
    ASSERT_GT(g.stamp[k], g.stamp[k - 1]);
    dropped += g.sequence[k] - g.sequence[k - 1] - 1;
    EXPECT_EQ(g.corner[k], static_cast<int>((g.corner[k - 1] + (g.sequence[k] - g.sequence[k - 1])) % 255)) << i;
  }
  EXPECT_LE(dropped, 2u) << st.incomplete << " incomplete, " << st.not_taken << " replaced before grab() took them";
  // The rate: within 10 % of the emulator's.
  const double span_s = static_cast<double>(g.stamp.back() - g.stamp.front()) * 1e-9;
  const double produced = static_cast<double>(g.sequence.back() - g.sequence.front());
  EXPECT_NEAR(produced / span_s, kFps, 0.1 * kFps);
  // On the host clock: the emulator stamps a frame with the host's wall clock as it fills it,
  // so the estimated offset, moved to the wall clock, is the smallest delay from filling to
  // our callback: positive, and well under a frame period.
  const double min_delay_ms = static_cast<double>(st.clock_offset_ns + wall_minus_mono) * 1e-6;
  EXPECT_GT(min_delay_ms, -0.5);
  EXPECT_LT(min_delay_ms, 1e3 / kFps);
  // The loop allocated nothing (the heap was sealed: this test build would have aborted);
  // Aravis' own threads did, about two blocks a frame.
  EXPECT_EQ(g.loop_allocations, 0u);
  EXPECT_GT(g.library_allocations, 0u);
  std::printf("60 frames: %llu allocations in the grab loop, %llu in Aravis' threads; smallest delay %.2f ms\n",
              static_cast<unsigned long long>(g.loop_allocations), static_cast<unsigned long long>(g.library_allocations),
              min_delay_ms);
  const double t0 = monotonicSeconds();
  cam.close();
  EXPECT_LT(monotonicSeconds() - t0, 1.0);
}

TEST_F(AravisEmulator, PixelFormatsTheEmulatorSends) {
  hal::AravisBus bus;
  for (const hal::PixelFormat f : {hal::PixelFormat::kMono16, hal::PixelFormat::kBayerRG8, hal::PixelFormat::kBayerBG8,
                                   hal::PixelFormat::kRgb8}) {
    SCOPED_TRACE(toString(f));
    hal::CameraConfig c = emulatorCamera();
    c.pixel_format = f;
    hal::AravisCamera cam;
    char err[256];
    ASSERT_TRUE(cam.open(bus, c, err, sizeof err)) << err;
    const Grab g = grabFrames(cam, 5, 5.0, f == hal::PixelFormat::kMono16 ? Pattern::kMono16LowByte : Pattern::kNone);
    ASSERT_EQ(g.frames, 5) << cam.error();
    EXPECT_EQ(g.off_pattern, 0);
    EXPECT_EQ(cam.stats().rejected, 0u);
  }
  // A format the emulator does not have is refused by name.
  hal::CameraConfig c = emulatorCamera();
  c.pixel_format = hal::PixelFormat::kYuv422Uyvy;
  hal::AravisCamera cam;
  char err[256];
  EXPECT_FALSE(cam.open(bus, c, err, sizeof err));
  EXPECT_EQ(std::string(err).rfind("pixel format", 0), 0u) << err;
  EXPECT_NE(std::string(err).find("refused"), std::string::npos) << err;
  // A setting the camera clamps without a word is caught when read back.
  c = emulatorCamera();
  c.fps = 2000;  // the emulator's most is 1000
  EXPECT_FALSE(cam.open(bus, c, err, sizeof err));
  EXPECT_STREQ(err, "frame rate 2000 fps refused (it gives 1000 fps)");
}

TEST_F(AravisEmulator, SoftwareTriggerSetsTheRate) {
  // Free running, the emulator would send 60 fps; triggered at 10 fps it sends 10 (each trigger
  // served on its internal 25 Hz tick, so the intervals are 80 or 120 ms). Twenty intervals
  // span 2 s give or take a tick; a trigger the loaded machine fires late moves one frame by
  // a 40 ms tick, 2 % of the span, so the 10 % bound holds through a few of them.
  hal::AravisBus bus;
  hal::CameraConfig c = emulatorCamera();
  c.trigger = hal::CameraTrigger::kSoftware;
  c.fps = 10.0;
  hal::AravisCamera cam;
  char err[256];
  ASSERT_TRUE(cam.open(bus, c, err, sizeof err)) << err;
  const Grab g = grabFrames(cam, 21, 6.0, Pattern::kMono8Ramp);
  ASSERT_EQ(g.frames, 21) << cam.error();
  EXPECT_EQ(g.off_pattern, 0);
  const double span_s = static_cast<double>(g.stamp.back() - g.stamp.front()) * 1e-9;
  EXPECT_NEAR(20.0 / span_s, 10.0, 1.0);
  EXPECT_EQ(g.loop_allocations, 0u);  // the trigger thread is Aravis' work, not the loop's
}

TEST_F(AravisEmulator, HardwareTriggerWithoutPulsesIsALostCamera) {
  // The emulator has no I/O lines: triggered on Line0 it never sends a frame.
  hal::AravisBus bus;
  hal::CameraConfig c = emulatorCamera();
  c.trigger = hal::CameraTrigger::kHardware;
  c.frame_timeout_ms = 300;
  hal::AravisCamera cam;
  char err[256];
  ASSERT_TRUE(cam.open(bus, c, err, sizeof err)) << err;
  const Grab g = grabFrames(cam, 1, 5.0, Pattern::kNone);
  EXPECT_EQ(g.frames, 0);
  ASSERT_TRUE(g.error);
  EXPECT_GT(g.error_after_s, 0.25);
  EXPECT_LT(g.error_after_s, 1.0);
  EXPECT_NE(std::string(cam.error()).find("no frame for 3"), std::string::npos) << cam.error();
  hal::Frame f;
  EXPECT_EQ(cam.grab(&f), hal::CameraStatus::kError);  // for good
  // The camera itself still answers: closed, it is free again at once (not after its
  // heartbeat expired), for this process or the next.
  cam.close();
  ASSERT_TRUE(cam.open(bus, emulatorCamera(), err, sizeof err)) << err;
  const Grab again = grabFrames(cam, 5, 3.0, Pattern::kMono8Ramp);
  EXPECT_EQ(again.frames, 5) << cam.error();
}

TEST_F(AravisEmulator, PacketLossShowsAsDroppedFrames) {
  // 10 packets in a thousand lost (the emulator's -r): about four frames in ten come
  // incomplete; their block ids are the gaps in the sequence numbers.
  emulator_.kill();
  startEmulator({"-r", "10"});
  if (IsSkipped()) return;
  hal::AravisBus bus;
  hal::AravisCamera cam;
  char err[256];
  ASSERT_TRUE(cam.open(bus, emulatorCamera(), err, sizeof err)) << err;
  hal::Frame f;
  hal::CameraStatus s = hal::CameraStatus::kNoFrame;
  for (int i = 0; i < 5000 && s == hal::CameraStatus::kNoFrame; ++i) {
    s = cam.grab(&f);
    sleepSeconds(0.001);
  }
  ASSERT_EQ(s, hal::CameraStatus::kNewFrame) << cam.error();
  const hal::AravisStats before = cam.stats();
  const std::uint32_t first = f.sequence;
  const Grab g = grabFrames(cam, 40, 15.0, Pattern::kMono8Ramp);
  const hal::AravisStats after = cam.stats();
  ASSERT_EQ(g.frames, 40) << cam.error();
  EXPECT_EQ(g.off_pattern, 0);  // an incomplete frame is never delivered
  const std::uint64_t gaps = g.sequence.back() - first - 40;
  const std::uint64_t lost = (after.incomplete - before.incomplete) + (after.not_taken - before.not_taken);
  EXPECT_GE(after.incomplete - before.incomplete, 5u);
  // Counted two ways (the camera's block ids, Aravis' buffer status), up to the frames the
  // stream thread handled while the counters were read.
  EXPECT_LE(std::max(gaps, lost) - std::min(gaps, lost), 3u) << "gaps " << gaps << ", incomplete or replaced " << lost;
}

// Taken: while this process grabs, the tool's open of the same camera is refused (exit 3,
// saying why) and the grab here goes on undisturbed. Aravis takes 2.5 s to give up on the
// control channel; the grab here spans that.
TEST_F(AravisEmulator, CameraTakenByAnotherProcessIsRefused) {
  if (!built(kTool)) return;
  hal::AravisBus bus;
  hal::AravisCamera cam;
  char err[256];
  ASSERT_TRUE(cam.open(bus, emulatorCamera(), err, sizeof err)) << err;
  ChildProcess tool;
  ASSERT_TRUE(tool.start({kTool, "aravis:127.0.0.1", "--frames", "10"}));
  const Grab g = grabFrames(cam, static_cast<int>(3.0 * kFps), 6.0, Pattern::kMono8Ramp);
  const ChildResult r = tool.wait(10);
  ASSERT_TRUE(r.exited) << r.err;
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("another application controls it (close it, or wait for its heartbeat to expire)"),
            std::string::npos)
      << r.err;
  ASSERT_FALSE(g.error) << cam.error();
  EXPECT_EQ(g.frames, static_cast<int>(3.0 * kFps));
  EXPECT_EQ(g.off_pattern, 0);
  // Undisturbed: the stream went on at the camera's rate with no packet lost. (Frames replaced
  // before this thread took them say how busy the machine is, not how the camera streams.)
  const hal::AravisStats st = cam.stats();
  EXPECT_LE(st.incomplete, 2u);
  const double span_s = static_cast<double>(g.stamp.back() - g.stamp.front()) * 1e-9;
  EXPECT_NEAR(static_cast<double>(g.sequence.back() - g.sequence.front()) / span_s, kFps, 0.1 * kFps);
}

// The tool as a user runs it: --list, and 100 frames by the camera's name. At the same time
// (each discovery waits a second for answers) the same discovery in-process, and a camera that
// is absent named with what was found.
TEST_F(AravisEmulator, ToolListsTheEmulatorAndGrabsAHundredFramesAsTheDoneCriterionSays) {
  if (!built(kTool)) return;
  const std::string dir = tempDir() + "/frames";
  ChildProcess list, tool;
  ASSERT_TRUE(list.start({kTool, "--list"}));
  ASSERT_TRUE(tool.start({kTool, "aravis:Aravis-Fake-GV01", "--frames", "100", "--fps", "60", "--out", dir}));
  hal::AravisBus bus;
  const hal::AravisDevice* d = bus.find("Aravis-Fake-GV01");
  ASSERT_NE(d, nullptr) << "discovery on " << g_network << " found " << bus.devices().size() << " devices";
  EXPECT_EQ(d->address, "127.0.0.1");
  EXPECT_EQ(d->serial, "GV01");
  EXPECT_EQ(bus.find("GV01"), d);  // by serial
  EXPECT_EQ(bus.find("127.0.0.1"), d);
  hal::AravisCamera absent;
  char err[256];
  hal::CameraConfig c = emulatorCamera();
  c.id = "Aravis-Fake-GV02";
  EXPECT_FALSE(absent.open(bus, c, err, sizeof err));
  EXPECT_STREQ(err, "not found (GenICam cameras found: Aravis-Fake-GV01 (127.0.0.1))");
  const ChildResult l = list.wait(20);
  ASSERT_TRUE(l.exited) << l.err;
  EXPECT_EQ(l.code, 0) << l.err;
  EXPECT_NE(l.out.find("aravis:Aravis-Fake-GV01  Aravis Fake GV01 at 127.0.0.1"), std::string::npos) << l.out;

  const ChildResult r = tool.wait(30);
  ASSERT_TRUE(r.exited) << r.err;
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<io::FrameRecord> frames = io::readFrameSequence(dir);
  ASSERT_EQ(frames.size(), 100u);
  std::uint64_t dropped = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    ASSERT_GT(frames[i].stamp_ns, frames[i - 1].stamp_ns) << i;  // strictly increasing
    ASSERT_GT(frames[i].sequence, frames[i - 1].sequence) << i;
    dropped += frames[i].sequence - frames[i - 1].sequence - 1;
  }
  EXPECT_LE(dropped, 2u) << r.out;
  const double span_s = static_cast<double>(frames.back().stamp_ns - frames.front().stamp_ns) * 1e-9;
  const double rate = 99.0 / span_s;
  EXPECT_NEAR(rate, kToolFps, 0.1 * kToolFps);
  // What the tool printed is what its files say.
  char expected[64];
  std::snprintf(expected, sizeof expected, "100 frames in %.3f s: %.2f fps received", span_s, rate);
  EXPECT_NE(r.out.find(expected), std::string::npos) << expected << "\n" << r.out;
  EXPECT_NE(r.out.find(", 0 allocations (Aravis' own threads: "), std::string::npos) << r.out;
  // The frames are the emulator's pattern (corner + x + y mod 255).
  const io::PgmImage img = io::readPgm(dir + "/" + frames[50].file);
  ASSERT_EQ(img.width, 320);
  long off = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      off += img.pixels[static_cast<std::size_t>(y * img.width + x)] != (img.pixels[0] + x + y) % 255;
  EXPECT_EQ(off, 0);
  std::filesystem::remove_all(std::filesystem::path(dir).parent_path());
}

// Killed mid-grab, or killed and restarted: the tool says the camera is lost and exits 1
// within 2 s of the kill; a grab after the restart works.
TEST_F(AravisEmulator, EmulatorKilledOrRestartedMidGrab) {
  if (!built(kTool)) return;
  for (const bool restart : {false, true}) {
    SCOPED_TRACE(restart ? "killed and restarted" : "killed");
    ChildProcess tool;
    // A 400 ms frame timeout (the default is 1 s) finds the loss sooner; the criterion is the
    // exit within 2 s of the kill.
    ASSERT_TRUE(tool.start({kTool, "aravis:127.0.0.1", "--frames", "300", "--timeout-ms", "400"}));
    const double deadline = monotonicSeconds() + 10.0;
    while (tool.outputSoFar().find("camera aravis:127.0.0.1: ") == std::string::npos && monotonicSeconds() < deadline)
      sleepSeconds(0.02);  // until the tool has the camera
    sleepSeconds(0.3);     // and frames come
    ASSERT_TRUE(tool.running()) << tool.wait(0).err;
    const double killed = monotonicSeconds();
    emulator_.kill();
    if (restart) {
      sleepSeconds(0.2);
      startEmulator({});
      if (IsSkipped()) return;
    }
    const ChildResult r = tool.wait(10);
    ASSERT_TRUE(r.exited) << "hung: killed at the deadline\n" << r.out << r.err;
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_LT(r.ended - killed, 2.0);
    EXPECT_TRUE(r.err.find("no frame for") != std::string::npos || r.err.find("control lost") != std::string::npos) << r.err;
    if (!restart) startEmulator({});
    if (IsSkipped()) return;
  }
  ChildProcess again;
  ASSERT_TRUE(again.start({kTool, "aravis:127.0.0.1", "--frames", "10"}));
  const ChildResult a = again.wait(20);
  EXPECT_EQ(a.code, 0) << a.err;
}

// In-process, the same loss: grab() reports it, close() does not wait for the dead camera.
TEST_F(AravisEmulator, LostCameraIsReportedAndClosedAtOnce) {
  hal::AravisBus bus;
  hal::AravisCamera cam;
  char err[256];
  hal::CameraConfig c = emulatorCamera();
  c.frame_timeout_ms = 500;
  ASSERT_TRUE(cam.open(bus, c, err, sizeof err)) << err;
  const Grab first = grabFrames(cam, 10, 5.0, Pattern::kMono8Ramp);
  ASSERT_EQ(first.frames, 10);
  emulator_.kill();
  const Grab rest = grabFrames(cam, 1000, 5.0, Pattern::kMono8Ramp);
  ASSERT_TRUE(rest.error);
  EXPECT_LT(rest.error_after_s, 1.0);
  EXPECT_NE(std::string(cam.error()).find("no frame for"), std::string::npos) << cam.error();
  const double t0 = monotonicSeconds();
  cam.close();
  EXPECT_LT(monotonicSeconds() - t0, 0.5);  // the GVCP retries to a dead camera would take 10 s
}

// The real board built with the Aravis backend, on a machine without its other devices: exit 3
// naming each, the camera that is there opened and the one that is not named with its backend.
TEST_F(AravisEmulator, RealBoardWithGenicamCamerasNamesWhatIsMissing) {
  if (!built(kRealBoard)) return;
  std::ifstream in("board/irb2000/board.json");
  std::stringstream text;
  text << in.rdbuf();
  std::string board = text.str();
  const std::size_t from = board.find("\"cameras\": [");
  const std::size_t to = board.find("],", from);
  ASSERT_NE(from, std::string::npos);
  board.replace(from, to + 1 - from,
                R"("cameras": [{"backend": "aravis", "id": "Aravis-Fake-GV01"}, {"backend": "aravis", "id": "Aravis-Fake-GV02"}])");
  const std::string dir = tempDir();
  std::ofstream(dir + "/board.json") << board;
  ChildProcess vgfc;
  ASSERT_TRUE(vgfc.start({kRealBoard, "--board", dir + "/board.json"}));
  const ChildResult r = vgfc.wait(30);
  ASSERT_TRUE(r.exited) << r.err;
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("camera 2 (aravis Aravis-Fake-GV02): not found (GenICam cameras found: Aravis-Fake-GV01 (127.0.0.1))"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("camera 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("CAN interface can0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("JR3 force sensor"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vgfc

int main(int argc, char** argv) {
  vgfc::chooseNetwork();  // first: a namespace can only be entered while single-threaded
  ::testing::InitGoogleTest(&argc, argv);
  std::printf("GigE Vision emulator on 127.0.0.1 in %s\n", vgfc::g_network.c_str());
  return RUN_ALL_TESTS();
}
