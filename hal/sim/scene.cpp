#include "hal/sim/scene.hpp"

#include <array>
#include <cmath>
#include <iterator>
#include <numbers>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "force/force_controller.hpp"
#include "io/file.hpp"
#include "io/json.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "base/image.hpp"

namespace vgfc::sim {

void checkScene(const CellScene& s, const io::JsonWhere& top);

namespace {

using io::Json;
using io::JsonWhere;
using Obj = io::JsonObject;

// A camera matrix: upper triangular with K(2,2) = 1, positive focal lengths.
Mat3 readK(const Obj& o, const char* key, const Mat3& current) {
  if (!o.has(key)) return current;
  const Mat3 k = io::readMat3(o.at(key), o.where(key));
  if (k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1 || !(k(0, 0) > 0) || !(k(1, 1) > 0))
    o.where(key).fail("expected an intrinsic matrix [[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]] with alpha, beta > 0");
  return k;
}

void readRig(const Obj& o, CellScene* s) {
  StereoRig& r = s->rig;
  r.cam[0].K = readK(o, "K1", r.cam[0].K);
  r.cam[1].K = readK(o, "K2", r.cam[1].K);
  for (int k = 0; k < 2; ++k) {
    const char* key = k == 0 ? "dist1" : "dist2";
    Vec2 d(r.cam[k].k1, r.cam[k].k2);
    o.vec<2>(key, &d, -1.0, 1.0);
    r.cam[k].k1 = d.x();
    r.cam[k].k2 = d.y();
  }
  o.pose("T_c1_b", &r.T_c1_b);
  o.pose("T_c1_c2", &r.T_c1_c2);
  o.integer("width", &r.width, 16, kMaxImageWidth);
  o.integer("height", &r.height, 16, kMaxImageHeight);
  if (r.width % 2 != 0) o.where("width").fail("expected an even width (UYVY packs pixel pairs)");
  o.num("fps", &s->fps, 1.0, 120.0);
  o.num("pixel_noise", &s->pixel_noise, 0.0, 50.0);
  o.numbers("phase_ms", &s->phase_s, 0.0, 1000.0, 1e-3);
  o.numbers("latency_ms", &s->latency_s, 0.0, 1000.0, 1e-3);
  o.numbers("exposure_gain", &s->exposure_gain, 0.05, 20.0);
  o.numbers("vignetting", &s->vignetting, 0.0, 0.95);
  o.numbers("blur_px", &s->blur_px, 0.0, 5.0);
  for (int k = 0; k < 2; ++k)
    if (s->phase_s[static_cast<std::size_t>(k)] >= 1.0 / s->fps)
      o.where("phase_ms")[static_cast<std::size_t>(k)].fail("expected a phase shorter than one frame period");
}

// The keys of each fault kind besides "kind" (docs/simulator.md, Faults), in the order they
// are listed, read and written.
enum FaultKey : unsigned {
  kKeyCamera = 1u << 0,    // camera: 1 or 2
  kKeyWindow = 1u << 1,    // from_s, to_s
  kKeyInstant = 1u << 2,   // t_s
  kKeyRect = 1u << 3,      // rect_px
  kKeyForce = 1u << 4,     // force_n
  kKeyCount = 1u << 5,     // count
  kKeyJoint = 1u << 6,     // joint
  kKeyEmcy = 1u << 7,      // emcy_code
  kKeyDuration = 1u << 8,  // duration_s
};
// Indexed by FaultKind.
constexpr unsigned kFaultKeys[] = {
    kKeyCamera | kKeyWindow,             // camera_drop
    kKeyCamera | kKeyWindow | kKeyRect,  // camera_occlusion
    kKeyWindow | kKeyForce,              // force_spike
    kKeyWindow,                          // wrench_nan
    kKeyInstant | kKeyCount,             // can_lost_frames
    kKeyInstant | kKeyJoint | kKeyEmcy,  // drive_fault
    kKeyInstant | kKeyJoint,             // heartbeat_lost
    kKeyInstant | kKeyDuration,          // controller_stall
    kKeyWindow,                          // jr3_frozen
    kKeyInstant,                         // relay_stuck
};
static_assert(std::size(kFaultKeys) == static_cast<std::size_t>(kFaultKindCount), "one key set per fault kind");

unsigned faultKeys(FaultKind k) { return kFaultKeys[static_cast<std::size_t>(k)]; }

std::string faultKindList() {
  std::string list;
  for (const char* name : kFaultKindNames) list += std::string(list.empty() ? "" : ", ") + name;
  return list;
}

void readFault(const Json& j, const JsonWhere& where, FaultSpec* f) {
  if (!j.is_object()) where.fail("expected a JSON object");
  if (!j.contains("kind") || !j.at("kind").is_string()) (where / "kind").fail("expected one of " + faultKindList());
  const std::string kind = j.at("kind").get<std::string>();
  if (!fromString(kind.c_str(), &f->kind))
    (where / "kind").fail("unknown fault kind '" + kind + "' (expected " + faultKindList() + ")");
  const unsigned keys = faultKeys(f->kind);
  std::array<const char*, 12> allowed{};
  int n = 0;
  allowed[n++] = "kind";
  if (keys & kKeyCamera) allowed[n++] = "camera";
  if (keys & kKeyWindow) {
    allowed[n++] = "from_s";
    allowed[n++] = "to_s";
  }
  if (keys & kKeyInstant) allowed[n++] = "t_s";
  if (keys & kKeyRect) allowed[n++] = "rect_px";
  if (keys & kKeyForce) allowed[n++] = "force_n";
  if (keys & kKeyCount) allowed[n++] = "count";
  if (keys & kKeyJoint) allowed[n++] = "joint";
  if (keys & kKeyEmcy) allowed[n++] = "emcy_code";
  if (keys & kKeyDuration) allowed[n++] = "duration_s";
  const Obj o(j, where, allowed.data(), n);
  const auto need = [&](const char* key, const char* what) {
    if (!o.has(key)) where.fail("a " + kind + " fault needs " + what);
  };
  if (keys & kKeyCamera) o.integer("camera", &f->camera, 1, 2);
  if (keys & kKeyWindow) {
    o.num("from_s", &f->from_s, 0.0, 1e6);
    o.num("to_s", &f->to_s, 0.0, 1e6);
    if (!o.has("from_s") || !o.has("to_s")) where.fail("a " + kind + " fault needs from_s and to_s");
    if (!(f->to_s > f->from_s)) o.where("to_s").fail("expected to_s > from_s");
  }
  if (keys & kKeyInstant) {
    need("t_s", "t_s");
    o.num("t_s", &f->t_s, 0.0, 1e6);
  }
  if (keys & kKeyRect) {
    need("rect_px", "rect_px [x0, y0, x1, y1]");
    const Json& r = o.at("rect_px");
    if (!r.is_array() || r.size() != 4) o.where("rect_px").fail("expected [x0, y0, x1, y1] (integers, pixels)");
    o.integers("rect_px", &f->rect_px, 0, kMaxImageWidth);
    if (f->rect_px[2] <= f->rect_px[0] || f->rect_px[3] <= f->rect_px[1])
      o.where("rect_px").fail("expected x1 > x0 and y1 > y0");
  }
  if (keys & kKeyForce) {
    need("force_n", "force_n [fx, fy, fz]");
    o.vec<3>("force_n", &f->force_n, -1e4, 1e4);
  }
  if (keys & kKeyCount) o.integer("count", &f->count, 1, 100000);
  if (keys & kKeyJoint) o.integer("joint", &f->joint, 1, 6);
  if (keys & kKeyEmcy) o.integer("emcy_code", &f->emcy_code, 1, 0xFFFF);
  if (keys & kKeyDuration) {
    need("duration_s", "duration_s");
    o.num("duration_s", &f->duration_s, 0.001, 3600.0);
  }
}

void readScene(const Json& root, const std::string& origin, CellScene* s) {
  const JsonWhere top{origin, ""};
  const Obj o(root, top,
              {"name", "seed", "rig", "pen", "board", "contact", "force_sensor", "robot", "target", "controller", "drives",
               "faults", "console_script"});
  o.str("name", &s->name);
  o.integer("seed", &s->seed, 0, (1LL << 53));
  if (const Json* j = o.child("rig"))
    readRig(Obj(*j, top / "rig",
                {"K1", "K2", "dist1", "dist2", "T_c1_b", "T_c1_c2", "width", "height", "fps", "pixel_noise", "phase_ms",
                 "latency_ms", "exposure_gain", "vignetting", "blur_px"}),
            s);
  if (const Json* j = o.child("pen")) {
    const Obj p(*j, top / "pen", {"xy_m", "yaw_deg", "grasp_offset_m", "length_error_m", "width_error_m"});
    p.vec<2>("xy_m", &s->pen_xy_m, -3.0, 3.0);
    p.deg("yaw_deg", &s->pen_yaw_rad, -180.0, 180.0);
    p.vec<3>("grasp_offset_m", &s->pen_offset_m, -0.01, 0.01);
    p.num("length_error_m", &s->pen_length_error_m, -0.005, 0.005);
    p.num("width_error_m", &s->pen_width_error_m, -0.004, 0.004);
  }
  if (const Json* j = o.child("board")) {
    const Obj b(*j, top / "board",
                {"plane", "centre_xy_m", "size_m", "dots_xy_m", "dot_radius_m", "ink_radius_m", "dot_grey", "grey"});
    Vec3 p(s->plane.p1, s->plane.p2, s->plane.p4);
    b.vec<3>("plane", &p, -5.0, 5.0);
    s->plane = force::BoardPlane{p.x(), p.y(), p.z()};
    if (s->plane.tilt() > 30.0 * kRadPerDeg) b.where("plane").fail("expected a board tilted less than 30 deg (|(p1, p2)| < 0.577)");
    b.vec<2>("centre_xy_m", &s->board_centre_xy_m, -3.0, 3.0);
    b.vec<2>("size_m", &s->board_size_m, 0.05, 1.5);
    b.num("dot_radius_m", &s->dot_radius_m, 0.0005, 0.02);
    b.num("ink_radius_m", &s->ink_radius_m, 0.0002, 0.005);
    b.num("dot_grey", &s->dot_grey, 0.0, 1.0);
    b.num("grey", &s->board_grey, 0.05, 1.0);
    if (b.has("dots_xy_m")) {
      const Json& d = b.at("dots_xy_m");
      if (!d.is_array() || d.size() < 2 || d.size() > 12)
        b.where("dots_xy_m").fail("expected an array of 2 to 12 dots [x, y]");
      s->dots_xy_m.clear();
      for (std::size_t i = 0; i < d.size(); ++i) {
        const Eigen::VectorXd xy = io::readVector(d[i], 2, b.where("dots_xy_m")[i]);
        s->dots_xy_m.push_back(Vec2(xy(0), xy(1)));
      }
    }
  }
  if (const Json* j = o.child("contact")) {
    const Obj c(*j, top / "contact", {"stiffness_n_per_m", "lateral_stiffness_n_per_m", "mu", "mu_static", "stick_speed_m_s"});
    c.num("stiffness_n_per_m", &s->stiffness_n_per_m, 1.0, 1e6);
    c.num("lateral_stiffness_n_per_m", &s->lateral_stiffness_n_per_m, 1.0, 1e6);
    c.num("mu", &s->mu, 0.0, 2.0);
    c.num("mu_static", &s->mu_static, 0.0, 2.0);
    c.num("stick_speed_m_s", &s->stick_speed_m_s, 0.0, 1.0);
    if (s->mu_static < s->mu) c.where("mu_static").fail("expected mu_static >= mu (the kinetic coefficient)");
  }
  if (const Json* j = o.child("force_sensor")) {
    const Obj f(*j, top / "force_sensor", {"noise_n", "noise_nm", "bias_n", "tool_mass_kg"});
    f.num("noise_n", &s->force_noise_n, 0.0, 50.0);
    f.num("noise_nm", &s->torque_noise_nm, 0.0, 5.0);
    f.vec<3>("bias_n", &s->force_bias_n, -100.0, 100.0);
    f.num("tool_mass_kg", &s->tool_mass_kg, 0.0, 10.0);
  }
  if (const Json* j = o.child("robot")) {
    const Obj r(*j, top / "robot", {"lag_s", "joint_offset_deg", "link_error_m", "encoder_noise_counts"});
    r.num("lag_s", &s->robot_lag_s, 0.0, 2.0);
    if (r.has("joint_offset_deg")) {
      Joints deg = s->joint_offset_rad / kRadPerDeg;
      r.vec<6>("joint_offset_deg", &deg, -5.0, 5.0);
      s->joint_offset_rad = deg * kRadPerDeg;
    }
    if (const Json* l = r.child("link_error_m")) {
      const Obj e(*l, top / "robot" / "link_error_m", {"d1_m", "a1_m", "a2_m", "a3_m", "d4_m", "d6_m", "tool_m"});
      LinkErrors& le = s->link_error;
      e.num("d1_m", &le.d1_m, -0.05, 0.05);
      e.num("a1_m", &le.a1_m, -0.05, 0.05);
      e.num("a2_m", &le.a2_m, -0.05, 0.05);
      e.num("a3_m", &le.a3_m, -0.05, 0.05);
      e.num("d4_m", &le.d4_m, -0.05, 0.05);
      e.num("d6_m", &le.d6_m, -0.05, 0.05);
      e.vec<3>("tool_m", &le.tool_m, -0.05, 0.05);
    }
    r.num("encoder_noise_counts", &s->encoder_noise_counts, 0.0, 1e5);
  }
  if (const Json* j = o.child("target")) {
    const Obj t(*j, top / "target", {"mounted", "inner_corners", "square_m", "border_m", "T_g_t"});
    t.boolean("mounted", &s->target_mounted);
    if (t.has("inner_corners")) {
      const Json& c = t.at("inner_corners");
      if (!c.is_array() || c.size() != 2) t.where("inner_corners").fail("expected [cols, rows], integers in [2, 20]");
      std::array<int, 2> cr{};
      t.integers("inner_corners", &cr, 2, 20);
      s->target_cols = cr[0];
      s->target_rows = cr[1];
    }
    t.num("square_m", &s->target_square_m, 0.002, 0.2);
    t.num("border_m", &s->target_border_m, 0.0, 0.2);
    t.pose("T_g_t", &s->T_g_t);
  }
  if (const Json* j = o.child("controller")) {
    const Obj c(*j, top / "controller", {"rate_hz", "force_ref_n", "draw_dof", "force_mode"});
    c.integer("rate_hz", &s->rate_hz, 1, 1000);
    c.num("force_ref_n", &s->force_ref_n, 0.0, 50.0);
    c.integer("draw_dof", &s->draw_dof, 3, 6);
    if (s->draw_dof != 3 && s->draw_dof != 6) c.where("draw_dof").fail("expected 3 or 6");
    if (c.has("force_mode")) {
      const Json& m = c.at("force_mode");
      force::ForceMode mode;
      if (!m.is_string() || !force::fromString(m.get<std::string>().c_str(), &mode))
        c.where("force_mode").fail("expected \"direct\" or \"impedance\"");
      s->force_mode = static_cast<int>(mode);
    }
  }
  if (const Json* j = o.child("drives")) {
    const Obj d(*j, top / "drives", {"quirks"});
    if (d.has("quirks")) {
      const Json& q = d.at("quirks");
      if (!q.is_array()) d.where("quirks").fail("expected an array of quirk names");
      s->drive_quirks = hal::DriveQuirks{};
      for (std::size_t i = 0; i < q.size(); ++i) {
        const std::string name = q[i].is_string() ? q[i].get<std::string>() : "";
        if (name == "sdo_no_size") s->drive_quirks.sdo_no_size = true;
        else if (name == "fixed_pdo_mapping") s->drive_quirks.fixed_pdo_mapping = true;
        else if (name == "tpdo_no_rtr_required") s->drive_quirks.tpdo_no_rtr_required = true;
        else d.where("quirks")[i].fail("expected one of sdo_no_size, fixed_pdo_mapping, tpdo_no_rtr_required");
      }
    }
  }
  if (o.has("faults")) {
    const Json& f = o.at("faults");
    if (!f.is_array() || f.size() > 32) o.where("faults").fail("expected an array of at most 32 faults");
    s->faults.clear();
    for (std::size_t i = 0; i < f.size(); ++i) {
      FaultSpec spec;
      readFault(f[i], o.where("faults")[i], &spec);
      s->faults.push_back(spec);
    }
  }
  if (o.has("console_script")) {
    const Json& c = o.at("console_script");
    const JsonWhere w = o.where("console_script");
    if (!c.is_array() || c.size() > CellScene::kMaxConsoleLines)
      w.fail("expected an array of at most " + std::to_string(CellScene::kMaxConsoleLines) + " {\"t_s\", \"line\"} objects");
    s->console_script.clear();
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Obj l(c[i], w[i], {"t_s", "line"});
      if (!l.has("t_s") || !l.has("line")) w[i].fail("expected {\"t_s\": seconds, \"line\": \"a console command\"}");
      CellScene::ConsoleLine line;
      l.num("t_s", &line.t_s, 0.0, 1e6);
      l.str("line", &line.line);
      if (!s->console_script.empty() && line.t_s < s->console_script.back().t_s)
        l.where("t_s").fail("expected the lines in time order");
      if (line.line.size() > CellScene::kMaxConsoleLineChars ||
          line.line.find_first_of("\r\n") != std::string::npos)
        l.where("line").fail("expected one line of at most " + std::to_string(CellScene::kMaxConsoleLineChars) + " characters");
      s->console_script.push_back(line);
    }
  }
  checkScene(*s, top);
}

}  // namespace

void checkScene(const CellScene& s, const JsonWhere& top) {
  // The height where the board is (p4 alone is its height at the base origin, which a steep
  // board puts far from the table).
  const double centre_z = s.plane.height(s.board_centre_xy_m.x(), s.board_centre_xy_m.y());
  if (!(std::abs(centre_z - cell::kTableZ_m) <= 0.5))
    (top / "board" / "plane")[2].fail("expected the board's height at its centre within 0.5 m of the table top");
  const Vec2 half = 0.5 * s.board_size_m;
  for (std::size_t i = 0; i < s.dots_xy_m.size(); ++i) {
    const Vec2 d = s.dots_xy_m[i] - s.board_centre_xy_m;
    if (std::abs(d.x()) > half.x() - 0.01 || std::abs(d.y()) > half.y() - 0.01)
      (top / "board" / "dots_xy_m")[i].fail("expected a dot on the board, 10 mm inside its edge (board.centre_xy_m, size_m)");
  }
  if (s.dot_grey >= s.board_grey)
    (top / "board" / "dot_grey").fail("expected dots darker than the board (dot_grey < board.grey)");
  // The holder (a 70 mm square block round the pen) stands on the table, not on the board.
  const double h = 0.5 * cell::kHolderSize_m * (std::abs(std::cos(s.pen_yaw_rad)) + std::abs(std::sin(s.pen_yaw_rad)));
  const Vec2 pen_rel = s.pen_xy_m - s.board_centre_xy_m;
  if (std::abs(pen_rel.x()) < half.x() + h && std::abs(pen_rel.y()) < half.y() + h)
    (top / "pen" / "xy_m").fail("expected the pen's holder beside the board, not on it (board.centre_xy_m, size_m)");
  for (int k = 0; k < 2; ++k) {
    const Camera& c = s.rig.cam[k];
    const Vec2 pp = c.K.block<2, 1>(0, 2);
    if (pp.x() < 0 || pp.y() < 0 || pp.x() > s.rig.width || pp.y() > s.rig.height)
      (top / "rig" / (k == 0 ? "K1" : "K2")).fail("expected the principal point inside the image");
  }
}

namespace {

Json faultToJson(const FaultSpec& f) {
  Json j;
  j["kind"] = toString(f.kind);
  const unsigned keys = faultKeys(f.kind);
  if (keys & kKeyCamera) j["camera"] = f.camera;
  if (keys & kKeyWindow) {
    j["from_s"] = f.from_s;
    j["to_s"] = f.to_s;
  }
  if (keys & kKeyInstant) j["t_s"] = f.t_s;
  if (keys & kKeyRect) j["rect_px"] = {f.rect_px[0], f.rect_px[1], f.rect_px[2], f.rect_px[3]};
  if (keys & kKeyForce) j["force_n"] = {f.force_n.x(), f.force_n.y(), f.force_n.z()};
  if (keys & kKeyCount) j["count"] = f.count;
  if (keys & kKeyJoint) j["joint"] = f.joint;
  if (keys & kKeyEmcy) j["emcy_code"] = f.emcy_code;
  if (keys & kKeyDuration) j["duration_s"] = f.duration_s;
  return j;
}

}  // namespace

CellScene defaultScene() {
  CellScene s;
  s.rig = cell::defaultRig();
  const Vec3 p = cell::thesisBoardPlane();
  s.plane = force::BoardPlane{p.x(), p.y(), p.z()};
  // Four dots in the area where the cameras see the tool (thesis_cell.hpp: X 0.88-1.22,
  // |Y| <= 0.12), listed along the shortest open path from the dot nearest the pen.
  s.dots_xy_m = {Vec2(0.96, 0.00), Vec2(0.98, 0.10), Vec2(1.12, 0.11), Vec2(1.16, 0.02)};
  s.target_cols = cell::kTargetCols;
  s.target_rows = cell::kTargetRows;
  s.target_square_m = cell::kTargetSquare_m;
  s.target_border_m = cell::kTargetBorder_m;
  s.T_g_t = cell::targetOnGripper();
  return s;
}

bool validScene(const CellScene& scene, const std::string& origin, std::string* error) {
  try {
    checkScene(scene, JsonWhere{origin, ""});
    return true;
  } catch (const io::IoError& e) {
    *error = e.what();
  }
  return false;
}

bool parseScene(const std::string& text, const std::string& origin, CellScene* out, std::string* error) {
  try {
    CellScene s = *out;
    readScene(io::parseJson(text, origin), origin, &s);
    *out = std::move(s);
    return true;
  } catch (const io::IoError& e) {
    *error = e.what();
  }
  return false;
}

bool loadScene(const std::string& path, CellScene* out, std::string* error) {
  std::string text;
  try {
    text = io::readFile(path, io::JsonLimits{}.max_bytes);
  } catch (const io::IoError& e) {
    *error = e.what();
    return false;
  }
  return parseScene(text, path, out, error);
}

std::string sceneToJson(const CellScene& s) {
  Json j;
  j["name"] = s.name;
  j["seed"] = s.seed;
  const StereoRig& r = s.rig;
  j["rig"] = {{"K1", io::matrixToJson(r.cam[0].K)},
              {"K2", io::matrixToJson(r.cam[1].K)},
              {"dist1", {r.cam[0].k1, r.cam[0].k2}},
              {"dist2", {r.cam[1].k1, r.cam[1].k2}},
              {"T_c1_b", io::poseToJson(r.T_c1_b)},
              {"T_c1_c2", io::poseToJson(r.T_c1_c2)},
              {"width", r.width},
              {"height", r.height},
              {"fps", s.fps},
              {"pixel_noise", s.pixel_noise},
              {"phase_ms", {s.phase_s[0] * 1e3, s.phase_s[1] * 1e3}},
              {"latency_ms", {s.latency_s[0] * 1e3, s.latency_s[1] * 1e3}},
              {"exposure_gain", {s.exposure_gain[0], s.exposure_gain[1]}},
              {"vignetting", {s.vignetting[0], s.vignetting[1]}},
              {"blur_px", {s.blur_px[0], s.blur_px[1]}}};
  j["pen"] = {{"xy_m", {s.pen_xy_m.x(), s.pen_xy_m.y()}},
              {"yaw_deg", s.pen_yaw_rad / kRadPerDeg},
              {"grasp_offset_m", {s.pen_offset_m.x(), s.pen_offset_m.y(), s.pen_offset_m.z()}},
              {"length_error_m", s.pen_length_error_m},
              {"width_error_m", s.pen_width_error_m}};
  Json dots = Json::array();
  for (const Vec2& d : s.dots_xy_m) dots.push_back({d.x(), d.y()});
  j["board"] = {{"plane", {s.plane.p1, s.plane.p2, s.plane.p4}},
                {"centre_xy_m", {s.board_centre_xy_m.x(), s.board_centre_xy_m.y()}},
                {"size_m", {s.board_size_m.x(), s.board_size_m.y()}},
                {"dots_xy_m", dots},
                {"dot_radius_m", s.dot_radius_m},
                {"ink_radius_m", s.ink_radius_m},
                {"dot_grey", s.dot_grey},
                {"grey", s.board_grey}};
  j["contact"] = {{"stiffness_n_per_m", s.stiffness_n_per_m},
                  {"lateral_stiffness_n_per_m", s.lateral_stiffness_n_per_m},
                  {"mu", s.mu},
                  {"mu_static", s.mu_static},
                  {"stick_speed_m_s", s.stick_speed_m_s}};
  j["force_sensor"] = {{"noise_n", s.force_noise_n},
                       {"noise_nm", s.torque_noise_nm},
                       {"bias_n", {s.force_bias_n.x(), s.force_bias_n.y(), s.force_bias_n.z()}},
                       {"tool_mass_kg", s.tool_mass_kg}};
  Json offsets = Json::array();
  for (int i = 0; i < 6; ++i) offsets.push_back(s.joint_offset_rad[i] / kRadPerDeg);
  const LinkErrors& le = s.link_error;
  j["robot"] = {{"lag_s", s.robot_lag_s},
                {"joint_offset_deg", offsets},
                {"link_error_m",
                 {{"d1_m", le.d1_m},
                  {"a1_m", le.a1_m},
                  {"a2_m", le.a2_m},
                  {"a3_m", le.a3_m},
                  {"d4_m", le.d4_m},
                  {"d6_m", le.d6_m},
                  {"tool_m", {le.tool_m.x(), le.tool_m.y(), le.tool_m.z()}}}},
                {"encoder_noise_counts", s.encoder_noise_counts}};
  j["target"] = {{"mounted", s.target_mounted},
                 {"inner_corners", {s.target_cols, s.target_rows}},
                 {"square_m", s.target_square_m},
                 {"border_m", s.target_border_m},
                 {"T_g_t", io::poseToJson(s.T_g_t)}};
  j["controller"] = {{"rate_hz", s.rate_hz},
                     {"force_ref_n", s.force_ref_n},
                     {"draw_dof", s.draw_dof},
                     {"force_mode", force::toString(static_cast<force::ForceMode>(s.force_mode))}};
  Json quirks = Json::array();
  if (s.drive_quirks.sdo_no_size) quirks.push_back("sdo_no_size");
  if (s.drive_quirks.fixed_pdo_mapping) quirks.push_back("fixed_pdo_mapping");
  if (s.drive_quirks.tpdo_no_rtr_required) quirks.push_back("tpdo_no_rtr_required");
  j["drives"] = {{"quirks", quirks}};
  Json faults = Json::array();
  for (const FaultSpec& f : s.faults) faults.push_back(faultToJson(f));
  j["faults"] = faults;
  if (!s.console_script.empty()) {
    Json script = Json::array();
    for (const CellScene::ConsoleLine& l : s.console_script) script.push_back({{"t_s", l.t_s}, {"line", l.line}});
    j["console_script"] = script;
  }
  return j.dump(2) + "\n";
}

Irb2000Geometry trueGeometry(const LinkErrors& e, const Irb2000Geometry& nominal) {
  Irb2000Geometry g = nominal;
  g.d1_m += e.d1_m;
  g.a1_m += e.a1_m;
  g.a2_m += e.a2_m;
  g.a3_m += e.a3_m;
  g.d4_m += e.d4_m;
  g.d6_m += e.d6_m;
  g.T_flange_g.translation() += e.tool_m;
  return g;
}

Pose holderPose(const CellScene& scene) { return cell::holderOnTable(scene.pen_xy_m, scene.pen_yaw_rad); }

}  // namespace vgfc::sim
