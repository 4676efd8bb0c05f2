// After the loop: summary.json (docs/mission.md gives its keys), written last, to a temporary
// file that is flushed to disk and renamed, so that a reader never sees half of it; a failed
// write leaves no temporary and makes the run fail (telemetry_lost, exit 1).
#include "firmware/firmware.hpp"

#include <nlohmann/json.hpp>

#include "io/error.hpp"
#include "io/file.hpp"

namespace vgfc::firmware {

using safety::FaultKind;

bool Firmware::writeSummary() {
  if (config_.out_dir.empty()) return true;
  using nlohmann::json;
  json s;
  s["ok"] = outcome_ == Outcome::kDone;
  s["board"] = config_.board_name;
  s["mission"] = mission_->name();
  s["scene"] = config_.scene_name;
  s["seed"] = config_.seed;
  s["sim_time_s"] = loop_summary_.sim_time_s;
  s["outcome"] = toString(outcome_);
  s["exit_code"] = exitCode(outcome_);
  const safety::Fault& c = supervisor_.cause();
  if (c.kind == FaultKind::kNone) {
    s["fault"] = nullptr;
  } else {
    char all[512];
    safety::describeFaults(supervisor_.mask(), all, sizeof all);
    s["fault"] = {{"kind", safety::toString(c.kind)},     {"severity", safety::toString(c.severity)},
                  {"t_s", hal::toSeconds(c.t_ns - t0_ns_)}, {"tick", c.tick},
                  {"detail", c.detail},                    {"all", all}};
  }
  json tasks = json::array();
  for (const TaskStats& t : tasks_)
    tasks.push_back({{"name", t.name}, {"rate_hz", t.rate_hz}, {"budget_us", t.budget_us}, {"runs", t.perf.runs()},
                     {"mean_us", t.perf.meanUs()}, {"max_us", t.perf.maxUs()}, {"overruns", t.perf.overruns()}});
  s["loop"] = {{"rate_hz", 1.0 / period_s_},
               {"ticks", loop_summary_.ticks},
               {"deadline_misses", loop_summary_.deadline_misses},
               {"budget_misses", loop_summary_.budget_misses},
               {"tick_cpu_max_us", loop_summary_.tick_cpu_max_us},
               {"tick_wcet_us", loop_summary_.tick_max_us},
               {"tick_p99_us", loop_summary_.tick_p99_us},
               {"tick_mean_us", loop_summary_.tick_mean_us},
               {"jitter_max_us", loop_summary_.jitter_max_us},
               {"jitter_p99_us", loop_summary_.jitter_p99_us},
               {"heap_allocs_after_seal", loop_summary_.heap_allocs_after_seal},
               {"telemetry_rows", loop_summary_.telemetry_rows},
               {"telemetry_dropped", loop_summary_.telemetry_dropped},
               {"telemetry_keep_every", loop_summary_.telemetry_keep_every},
               {"tasks", tasks}};
  // The run's controller settings; the mission adds its own (the servo's rate, its modes).
  s["controller"] = {{"rate_hz", 1.0 / period_s_},
                     {"vision_rate_hz", config_.camera_fps > 0.0 ? json(config_.camera_fps) : json(nullptr)}};
  if (!config_.record_dir.empty())
    s["record"] = {{"dir", config_.record_dir},
                   {"frames", recorder_.recorded()},
                   {"dropped", recorder_.dropped()},
                   {"failed", recorder_.failed()}};
  mission_->summarize(&s);
  if (config_.simulation != nullptr) config_.simulation->summarize(&s);
  const std::string path = config_.out_dir + "/summary.json";
  try {
    io::writeFileAtomic(path, s.dump(2) + "\n");
  } catch (const io::IoError& e) {
    // Nothing half-written is left (the temporary is removed); the run is not ok: exit 1.
    message_ = std::string("telemetry_lost: ") + e.what();
    say("vgfc: %s\n", message_.c_str());
    return false;
  }
  return true;
}

}  // namespace vgfc::firmware
