#include "hal/aravis/aravis_camera.hpp"

#include <arpa/inet.h>
#include <pthread.h>
#include <sched.h>
#include <arv.h>
#include <dirent.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <mutex>
#include <thread>

#include "base/heap.hpp"
#include "hal/aravis/latest_frame.hpp"
#include "hal/aravis/stream_timing.hpp"
#include "hal/platform.hpp"

namespace vgfc::hal {
namespace {

TimeNs monotonicNow() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<TimeNs>(t.tv_sec) * kNsPerS + t.tv_nsec;
}

bool isIpv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

// The process' threads (init only: reads /proc).
std::vector<long> threadIds() {
  std::vector<long> ids;
  if (DIR* d = opendir("/proc/self/task")) {
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') ids.push_back(std::strtol(e->d_name, nullptr, 10));
    closedir(d);
  }
  return ids;
}

// The threads started since `before` are Aravis' (its heartbeat and stream threads, the USB
// event thread of discovery): marks them for the heap guard and appends them to `marked`.
void markNewThreadsAsLibrary(const std::vector<long>& before, std::vector<long>* marked) {
  for (long tid : threadIds())
    if (std::find(before.begin(), before.end(), tid) == before.end() && heap::markLibraryThread(tid))
      marked->push_back(tid);
}

const char* orEmpty(const char* s) { return s != nullptr ? s : ""; }

}  // namespace

// ---- what the stream thread and the loop share ------------------------------------------------

struct AravisCamera::Stream {
  ArvStream* stream = nullptr;
  ArvDevice* device = nullptr;
  gulong control_lost_handler = 0;
  std::vector<std::uint8_t> memory;  // the pool's buffers, back to back
  LatestFrame latest;
  // Fixed at open.
  PixelFormat format = PixelFormat::kMono8;
  int width = 0, height = 0, mono16_shift = 8;
  // The stream thread's own.
  DeviceClockSync clock;
  std::uint64_t last_id = 0;
  std::uint32_t sequence = 0;
  // Written by the stream (or heartbeat) thread, read by the loop.
  std::atomic<TimeNs> last_frame_ns{0};
  std::atomic<bool> control_lost{false};
  std::atomic<std::uint64_t> incomplete{0}, rejected{0};
  std::atomic<std::int64_t> clock_offset_ns{0};
  std::atomic<bool> realtime{false};

  void onBuffer(ArvBuffer* b);
};

void AravisCamera::Stream::onBuffer(ArvBuffer* b) {
  const TimeNs arrival = monotonicNow();
  if (arv_buffer_get_status(b) != ARV_BUFFER_STATUS_SUCCESS) {
    incomplete.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  size_t bytes = 0;
  const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_image_data(b, &bytes));
  PixelFormat f{};
  if (arv_buffer_get_payload_type(b) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE || data == nullptr ||
      !pixelFormatFromCode(arv_buffer_get_image_pixel_format(b), &f) || f != format ||
      arv_buffer_get_image_width(b) != width || arv_buffer_get_image_height(b) != height ||
      convertToY8(format, data, bytes, width, height, mono16_shift, latest.back()) != ConvertStatus::kOk) {
    rejected.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint64_t id = arv_buffer_get_frame_id(b);
  sequence += sequence == 0 ? 1u : static_cast<std::uint32_t>(framesBetweenIds(last_id, id));
  last_id = id;
  const std::uint64_t device_ns = arv_buffer_get_timestamp(b);
  const TimeNs stamp = device_ns != 0 ? clock.map(device_ns, arrival) : arrival;
  clock_offset_ns.store(stamp - static_cast<std::int64_t>(device_ns), std::memory_order_relaxed);
  latest.publish(sequence, stamp);
  last_frame_ns.store(arrival, std::memory_order_release);
}

namespace {

// Runs in Aravis' stream thread. The buffer is already back in the stream's output queue when
// its BUFFER_DONE comes, so emptying that queue into the input queue here keeps the whole pool
// in use without the loop ever touching Aravis.
void streamCallback(void* user, ArvStreamCallbackType type, ArvBuffer* buffer) {
  auto* s = static_cast<AravisCamera::Stream*>(user);
  if (type == ARV_STREAM_CALLBACK_TYPE_INIT) {
    sched_param p{};
    p.sched_priority = kPriorityCameraStream;
    s->realtime.store(pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0);  // refused: stays as it is
    return;
  }
  if (type != ARV_STREAM_CALLBACK_TYPE_BUFFER_DONE || buffer == nullptr) return;
  s->onBuffer(buffer);
  while (ArvBuffer* done = arv_stream_try_pop_buffer(s->stream)) arv_stream_push_buffer(s->stream, done);
}

// Runs in Aravis' heartbeat thread.
void controlLost(ArvDevice*, gpointer user) {
  static_cast<AravisCamera::Stream*>(user)->control_lost.store(true, std::memory_order_release);
}

// Stops the acquisition and gives the camera back: a few ms when it answers. Its stream thread
// goes with the stream, its heartbeat thread with the camera; then they are no longer marked.
void giveBack(ArvCamera* camera, std::unique_ptr<AravisCamera::Stream> stream, const std::vector<long>& threads) {
  if (camera != nullptr && stream) arv_camera_stop_acquisition(camera, nullptr);
  if (stream && stream->stream != nullptr) g_object_unref(stream->stream);
  stream.reset();
  if (camera != nullptr) g_object_unref(camera);
  for (long tid : threads) heap::unmarkLibraryThread(tid);
}

// A camera that may not answer (lost, or controlled by another application) is released in a
// thread of its own, a library's for the heap guard, and waited for a moment: long enough for
// a camera that answers (a hardware trigger without pulses, a cable back in), so that it is
// free for the next application at once; one that does not answer would hold the caller for
// each command's GVCP retries (5 x 500 ms), so it is left to finish, or to the process' exit.
struct BackgroundRelease {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
};

void releaseWithoutWaiting(ArvCamera* camera, std::unique_ptr<AravisCamera::Stream> stream, std::vector<long> threads) {
  constexpr auto kWait = std::chrono::milliseconds(100);
  auto job = std::make_shared<BackgroundRelease>();
  std::thread([job, camera, stream = std::move(stream), threads = std::move(threads)]() mutable {
    const long tid = syscall(SYS_gettid);
    const bool marked = heap::markLibraryThread(tid);
    giveBack(camera, std::move(stream), threads);
    {
      const std::lock_guard<std::mutex> lock(job->m);
      job->done = true;
    }
    job->cv.notify_all();
    if (marked) heap::unmarkLibraryThread(tid);
  }).detach();
  std::unique_lock<std::mutex> lock(job->m);
  job->cv.wait_for(lock, kWait, [&] { return job->done; });
}

}  // namespace

// ---- the bus ----------------------------------------------------------------------------------

struct AravisBus::Trigger {
  std::mutex mutex;
  std::condition_variable wake;
  bool stop = false;
  double fps = 0.0;
  std::vector<AravisCamera*> cameras;
  std::thread thread;
};

AravisBus::AravisBus() = default;

AravisBus::~AravisBus() {
  if (!trigger_ || !trigger_->thread.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(trigger_->mutex);
    trigger_->stop = true;
  }
  trigger_->wake.notify_all();
  trigger_->thread.join();
}

const std::vector<AravisDevice>& AravisBus::devices() {
  if (!discovered_) {
    const std::vector<long> before = threadIds();
    arv_update_device_list();
    std::vector<long> marked;  // the USB event thread lives as long as Aravis
    markNewThreadsAsLibrary(before, &marked);
    for (unsigned i = 0; i < arv_get_n_devices(); ++i)
      devices_.push_back({orEmpty(arv_get_device_id(i)), orEmpty(arv_get_device_vendor(i)), orEmpty(arv_get_device_model(i)),
                          orEmpty(arv_get_device_serial_nbr(i)), orEmpty(arv_get_device_address(i)),
                          orEmpty(arv_get_device_physical_id(i)), orEmpty(arv_get_device_protocol(i))});
    discovered_ = true;
  }
  return devices_;
}

const AravisDevice* AravisBus::find(const std::string& id) {
  for (const AravisDevice& d : devices())
    if (id == d.id || id == d.serial || id == d.address || (!d.physical_id.empty() && id == d.physical_id)) return &d;
  return nullptr;
}

bool AravisBus::addSoftwareTrigger(AravisCamera* camera, double fps, char* error, int n) {
  if (!trigger_) trigger_ = std::make_unique<Trigger>();
  Trigger& t = *trigger_;
  std::lock_guard<std::mutex> lock(t.mutex);
  if (!t.cameras.empty() && std::fabs(fps - t.fps) > 1e-9) {
    std::snprintf(error, static_cast<std::size_t>(n),
                  "software-triggered cameras fire together, so they need one fps (%g, not %g)", t.fps, fps);
    return false;
  }
  t.cameras.push_back(camera);
  if (!t.thread.joinable()) {
    t.fps = fps;
    t.stop = false;
    t.thread = std::thread(&AravisBus::triggerMain, this, fps);
  }
  return true;
}

void AravisBus::removeSoftwareTrigger(AravisCamera* camera) {
  if (!trigger_) return;
  Trigger& t = *trigger_;
  {
    std::lock_guard<std::mutex> lock(t.mutex);
    t.cameras.erase(std::remove(t.cameras.begin(), t.cameras.end(), camera), t.cameras.end());
    if (!t.cameras.empty()) return;
    t.stop = true;
  }
  t.wake.notify_all();
  if (t.thread.joinable()) t.thread.join();
}

// Fires the software-triggered cameras back to back once per period.
void AravisBus::triggerMain(double fps) {
  const long tid = syscall(SYS_gettid);
  heap::markLibraryThread(tid);  // each trigger is a GVCP packet that Aravis allocates
  // At the camera stream's priority where the system allows: a trigger a loaded machine fires
  // late lands on the camera's next frame slot with the one after it, and a frame is lost.
  sched_param sp{};
  sp.sched_priority = kPriorityCameraStream;
  pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);  // refused: stays as it is
  Trigger& t = *trigger_;
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / fps));
  auto next = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(t.mutex);
  while (!t.stop) {
    for (AravisCamera* c : t.cameras) c->softwareTrigger();
    next += period;
    t.wake.wait_until(lock, next, [&t] { return t.stop; });
  }
  heap::unmarkLibraryThread(tid);
}

// ---- the camera -------------------------------------------------------------------------------

AravisCamera::AravisCamera() = default;
AravisCamera::~AravisCamera() { close(); }

bool AravisCamera::fail(char* error, int n, const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(error, static_cast<std::size_t>(n), fmt, args);
  va_end(args);
  close();
  return false;
}

void AravisCamera::softwareTrigger() {
  if (camera_ != nullptr && !lost_.load(std::memory_order_relaxed)) arv_camera_software_trigger(camera_, nullptr);
}

bool AravisCamera::open(AravisBus& bus, const CameraConfig& config, char* error, int n) {
  close();
  config_ = config;
  bus_ = &bus;
  GError* e = nullptr;
  char why[192];
  auto takeError = [&] {
    std::snprintf(why, sizeof why, "%s", e != nullptr ? e->message : "no reason given");
    g_clear_error(&e);
    return why;
  };
  auto refused = [&](const char* what) { return fail(error, n, "%s refused (%s)", what, takeError()); };

  // Where it is. An address is opened directly; a name needs discovery, and opening by the
  // address that discovery reports makes Aravis use the interface the camera answered on.
  std::string address = config.id;
  if (!isIpv4(config.id)) {
    const AravisDevice* d = bus.find(config.id);
    if (d == nullptr) {
      std::string found;
      for (const AravisDevice& k : bus.devices()) found += (found.empty() ? "" : ", ") + k.id + " (" + k.address + ")";
      return fail(error, n, "not found (GenICam cameras found: %s)", found.empty() ? "none" : found.c_str());
    }
    address = d->address.empty() ? d->id : d->address;
  }
  const std::vector<long> threads_before = threadIds();
  camera_ = arv_camera_new(address.c_str(), &e);
  if (camera_ == nullptr) return fail(error, n, "cannot be opened at %s (%s)", address.c_str(), takeError());
  ArvDevice* device = arv_camera_get_device(camera_);
  description_ = std::string(orEmpty(arv_camera_get_vendor_name(camera_, nullptr))) + " " +
                 orEmpty(arv_camera_get_model_name(camera_, nullptr)) + " " +
                 orEmpty(arv_camera_get_device_serial_number(camera_, nullptr)) + " at " + address;
  if (arv_camera_is_gv_device(camera_) && !arv_gv_device_is_controller(ARV_GV_DEVICE(device))) {
    // Not ours to release either: Aravis' release writes to the camera, and a camera need not
    // answer one that does not control it (the emulator does not: 5 x 500 ms of GVCP retries).
    // Left like a lost camera, its heartbeat thread counted as a library's.
    markNewThreadsAsLibrary(threads_before, &library_threads_);
    lost_ = true;
    return fail(error, n, "another application controls it (close it, or wait for its heartbeat to expire)");
  }

  // The settings, each read back: cameras clamp what they cannot do without a word.
  arv_camera_set_pixel_format(camera_, pfncCode(config.pixel_format), &e);
  if (e != nullptr) return refused("pixel format");
  if (const ArvPixelFormat got = arv_camera_get_pixel_format(camera_, nullptr); got != pfncCode(config.pixel_format))
    return fail(error, n, "pixel format %s refused (it gives 0x%08x)", toString(config.pixel_format), got);
  if (config.binning != 1 || arv_camera_is_binning_available(camera_, nullptr)) {
    arv_camera_set_binning(camera_, config.binning, config.binning, &e);
    if (e != nullptr) return refused("binning");
    gint bx = 0, by = 0;
    arv_camera_get_binning(camera_, &bx, &by, nullptr);
    if (bx != config.binning || by != config.binning)
      return fail(error, n, "binning %d refused (it gives %dx%d)", config.binning, bx, by);
  }
  // The offsets' bounds depend on the size: the size first, at offset 0.
  arv_camera_set_region(camera_, 0, 0, config.width, config.height, &e);
  if (e != nullptr) return refused("region");
  gint lo = 0, max_w = 0, max_h = 0;
  arv_camera_get_width_bounds(camera_, &lo, &max_w, nullptr);
  arv_camera_get_height_bounds(camera_, &lo, &max_h, nullptr);
  const int x = config.offset_x >= 0 ? config.offset_x : std::max(0, (max_w - config.width) / 4 * 2);
  const int y = config.offset_y >= 0 ? config.offset_y : std::max(0, (max_h - config.height) / 4 * 2);
  arv_camera_set_region(camera_, x, y, config.width, config.height, &e);
  if (e != nullptr) return refused("region");
  gint gx = 0, gy = 0, gw = 0, gh = 0;
  arv_camera_get_region(camera_, &gx, &gy, &gw, &gh, nullptr);
  if (gx != x || gy != y || gw != config.width || gh != config.height)
    return fail(error, n, "region %dx%d at (%d, %d) refused (it gives %dx%d at (%d, %d); at most %dx%d)", config.width,
                config.height, x, y, gw, gh, gx, gy, max_w, max_h);
  if (config.exposure_us > 0.0) {
    arv_camera_set_exposure_time(camera_, config.exposure_us, &e);
    if (e != nullptr) return refused("exposure");
    const double got = arv_camera_get_exposure_time(camera_, nullptr);
    if (std::fabs(got - config.exposure_us) > 0.01 * config.exposure_us + 1.0)
      return fail(error, n, "exposure %g us refused (it gives %g us)", config.exposure_us, got);
  }
  if (config.gain >= 0.0) {
    arv_camera_set_gain(camera_, config.gain, &e);
    if (e != nullptr) return refused("gain");
    const double got = arv_camera_get_gain(camera_, nullptr);
    if (std::fabs(got - config.gain) > 0.01 * config.gain + 0.01)
      return fail(error, n, "gain %g refused (it gives %g)", config.gain, got);
  }
  if (config.trigger == CameraTrigger::kFreeRun) {
    if (arv_camera_is_software_trigger_supported(camera_, nullptr)) arv_camera_clear_triggers(camera_, &e);
    if (e != nullptr) return refused("free run (clearing the triggers)");
    arv_camera_set_frame_rate(camera_, config.fps, &e);
    if (e != nullptr) return refused("frame rate");
    const double got = arv_camera_get_frame_rate(camera_, nullptr);
    if (std::fabs(got - config.fps) > 0.01 * config.fps)
      return fail(error, n, "frame rate %g fps refused (it gives %g fps)", config.fps, got);
  } else {
    const bool software = config.trigger == CameraTrigger::kSoftware;
    arv_camera_set_trigger(camera_, software ? "Software" : config.trigger_line.c_str(), &e);
    if (e != nullptr) return refused(software ? "software trigger" : "hardware trigger");
  }
  if (config.packet_size > 0 && arv_camera_is_gv_device(camera_)) {
    arv_camera_gv_set_packet_size(camera_, config.packet_size, &e);
    if (e != nullptr) return refused("packet size");
  }
  const guint payload = arv_camera_get_payload(camera_, &e);
  if (e != nullptr) return refused("payload size");
  const std::size_t needed = frameBytes(config.pixel_format, config.width, config.height);
  if (payload < needed)
    return fail(error, n, "a %dx%d %s frame needs %zu bytes, the camera sends %u", config.width, config.height,
                toString(config.pixel_format), needed, payload);

  // The images, the pool, the stream.
  stream_ = std::make_unique<Stream>();
  Stream& s = *stream_;
  s.device = device;
  s.format = config.pixel_format;
  s.width = config.width;
  s.height = config.height;
  s.mono16_shift = config.mono16_shift;
  if (!s.latest.resize(config.width, config.height))
    return fail(error, n, "a %dx%d region does not fit a Y8 image (at most %dx%d)", config.width, config.height,
                kMaxImageWidth, kMaxImageHeight);
  // No buffer is in the stream yet, so no callback can come before its pointer is set.
  s.stream = arv_camera_create_stream(camera_, streamCallback, &s, &e);
  if (s.stream == nullptr) return refused("stream");
  s.memory.assign(static_cast<std::size_t>(config.buffers) * payload, 0);
  for (int i = 0; i < config.buffers; ++i)
    arv_stream_push_buffer(s.stream, arv_buffer_new(payload, s.memory.data() + static_cast<std::size_t>(i) * payload));
  s.control_lost_handler = g_signal_connect(device, "control-lost", G_CALLBACK(controlLost), &s);
  timeout_ns_ = static_cast<TimeNs>(config.frame_timeout_ms) * kNsPerMs;
  s.last_frame_ns.store(monotonicNow());
  arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &e);
  if (e != nullptr) return refused("continuous acquisition");
  arv_camera_start_acquisition(camera_, &e);
  if (e != nullptr) return refused("acquisition start");
  markNewThreadsAsLibrary(threads_before, &library_threads_);
  if (config.trigger == CameraTrigger::kSoftware && !bus.addSoftwareTrigger(this, config.fps, why, sizeof why))
    return fail(error, n, "%s", why);
  return true;
}

CameraStatus AravisCamera::grab(Frame* out) {
  if (!stream_ || lost_.load(std::memory_order_relaxed)) return CameraStatus::kError;
  Stream& s = *stream_;
  if (s.control_lost.load(std::memory_order_acquire)) {
    lost_ = true;
    std::snprintf(error_, sizeof error_, "control lost (another application took the camera, or it restarted)");
    return CameraStatus::kError;
  }
  if (s.latest.take(out)) return CameraStatus::kNewFrame;
  const TimeNs quiet = monotonicNow() - s.last_frame_ns.load(std::memory_order_acquire);
  if (quiet > timeout_ns_) {
    lost_ = true;
    std::snprintf(error_, sizeof error_, "no frame for %lld ms", static_cast<long long>(quiet / kNsPerMs));
    return CameraStatus::kError;
  }
  return CameraStatus::kNoFrame;
}

AravisStats AravisCamera::stats() const {
  AravisStats st;
  if (!stream_) return st;
  st.delivered = stream_->latest.published();
  st.incomplete = stream_->incomplete.load(std::memory_order_relaxed);
  st.rejected = stream_->rejected.load(std::memory_order_relaxed);
  st.not_taken = stream_->latest.overwritten();
  st.clock_offset_ns = stream_->clock_offset_ns.load(std::memory_order_relaxed);
  st.realtime_stream = stream_->realtime.load(std::memory_order_relaxed);
  return st;
}

void AravisCamera::close() {
  if (bus_ != nullptr) bus_->removeSoftwareTrigger(this);
  if (stream_ && stream_->control_lost_handler != 0) {
    g_signal_handler_disconnect(stream_->device, stream_->control_lost_handler);
    stream_->control_lost_handler = 0;
  }
  if (camera_ != nullptr) {
    if (lost_.load()) releaseWithoutWaiting(camera_, std::move(stream_), library_threads_);
    else giveBack(camera_, std::move(stream_), library_threads_);
  }
  camera_ = nullptr;
  stream_.reset();
  library_threads_.clear();
  lost_ = false;
  error_[0] = '\0';
}

}  // namespace vgfc::hal
