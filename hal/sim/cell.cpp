#include "hal/sim/cell.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "hal/sim/pen_model.hpp"
#include "hal/socketcan/cia402.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::sim {
namespace {

constexpr double kGravity = 9.81;
constexpr double kPenMass_kg = 0.020;
constexpr double kTargetMass_kg = 0.250;
// Reflectances (render.hpp's grey = 235 r shading + 10): white board and light plastic about
// 200 and 150 grey levels, black marks about 20-35, the table about 110, the ink about 115
// (the board and its dots: the scene's board.grey and board.dot_grey).
constexpr double kWhite = 0.85;
constexpr double kBlack = 0.08;
constexpr double kTable = 0.45;
constexpr std::uint8_t kInkTexel = 141;  // 0.85 * 141 / 255 = 0.47: a red or blue marker in Y
constexpr double kInkStep_m = 0.00025;
constexpr double kTraceStep_m = 0.0005;
constexpr std::size_t kTraceCapacity = 1 << 16;
constexpr std::size_t kForceTraceCapacity = 1 << 18;  // 524 s at 2 ms
// The fingers: 12 x 8 x 32 mm, from the body down to 2 mm below the tool centre point; closed
// they touch the pen's sides, open they stand 30 mm off the axis.
const Vec3 kFingerSize(0.012, 0.008, 0.032);
const double kFingerCentreZ = -0.014;
constexpr double kFingerOpenY = 0.030;
// The flange and the JR3 above the gripper body.
const Vec3 kWristCentre_g(0.0, 0.0, -0.160);
const Vec3 kWristSize(0.090, 0.090, 0.080);

Mat3 rotZ(double a) { return rotationFromAngleAxis(Vec3(0, 0, a)); }

double penTipHeightInHolder() { return cell::kTableZ_m + cell::kHolderHeight_m - cell::kPenDepthInHolder_m; }

Pose penInHolder(const CellScene& s, const Pose& t_b_o) {
  // z_p up (tip to cap); x_p, y_p turned so that the nominal grasp gives cell::penInGripper().
  const Vec3 tip(s.pen_xy_m.x(), s.pen_xy_m.y(), penTipHeightInHolder());
  return makePose(rotZ(s.pen_yaw_rad + M_PI), tip + t_b_o.linear() * s.pen_offset_m);
}

}  // namespace

void CellClock::sleepUntil(hal::TimeNs deadline_ns) {
  for (Stall& s : stalls_) {
    if (s.done || deadline_ns < s.from_ns) continue;
    s.done = true;
    if (s.from_ns + s.duration_ns > deadline_ns) deadline_ns = s.from_ns + s.duration_ns;
  }
  SteppedClock::sleepUntil(deadline_ns);
}

SimCell::SimCell(const CellScene& scene, const ArmConfig& arm, const Joints& q0_rad, const CellDevices& devices,
                 std::uint64_t seed)
    : scene_(scene),
      dev_(devices),
      seed_(seed),
      arm_(arm, devices.drives, q0_rad),
      contact_(ContactConfig{scene.stiffness_n_per_m, scene.lateral_stiffness_n_per_m, scene.mu_static, scene.mu,
                             scene.stick_speed_m_s, kPenTipRadius_m},
               scene.plane),
      force_model_(ForceSensorConfig{6, 8000.0, 0.0, Vec3::Zero(), 1e9, static_cast<unsigned>(seed)}),
      torque_model_(ForceSensorConfig{6, 8000.0, 0.0, Vec3::Zero(), 1e9, static_cast<unsigned>(seed + 1)}),
      noise_(seed * 0x9E3779B97F4A7C15ull + 0x5EED) {
  T_b_o_ = cell::holderOnTable(scene.pen_xy_m, scene.pen_yaw_rad);
  T_b_p_ = penInHolder(scene_, T_b_o_);
  fault_done_.assign(scene_.faults.size(), 0);
  truth_.trace.resize(kTraceCapacity);
  truth_.force_trace.resize(kForceTraceCapacity);
  for (int k = 0; k < 2; ++k) {
    SensorModel& m = sensor_[static_cast<std::size_t>(k)];
    m.noise_sigma = scene_.pixel_noise;
    m.exposure_gain = scene_.exposure_gain[static_cast<std::size_t>(k)];
    m.vignetting = scene_.vignetting[static_cast<std::size_t>(k)];
    m.blur_sigma_px = scene_.blur_px[static_cast<std::size_t>(k)];
  }
  buildScene();
  for (int k = 0; k < 2; ++k) {
    const auto i = static_cast<std::size_t>(k);
    renderers_[i] = std::make_unique<Renderer>(scene_.rig.cam[k], scene_.rig.width, scene_.rig.height);
    period_ns_[i] = static_cast<hal::TimeNs>(std::llround(1e9 / scene_.fps));
    phase_ns_[i] = static_cast<hal::TimeNs>(std::llround(scene_.phase_s[i] * 1e9));
    latency_ns_[i] = static_cast<hal::TimeNs>(std::llround(scene_.latency_s[i] * 1e9));
  }
  contact_.update(Vec3(0, 0, 1e3), Vec3::Zero());
}

SimCell::~SimCell() = default;

Vec2 SimCell::baseToBoard(const Vec2& xy) const {
  const Vec3 p(xy.x(), xy.y(), scene_.plane.height(xy.x(), xy.y()));
  return (T_b_w_.inverse() * p).head<2>();
}

Vec2 SimCell::boardToBase(const Vec2& uv) const { return (T_b_w_ * Vec3(uv.x(), uv.y(), 0.0)).head<2>(); }

void SimCell::buildScene() {
  Scene& s = render_scene_;
  s.lighting.direction_b = Vec3(-0.5, -0.3, -1.0).normalized();  // from above, behind the cameras
  s.lighting.ambient = 0.5;
  s.lighting.diffuse = 0.5;
  s.background_reflectance = 0.35;

  // The table top.
  Patch table;
  table.T_body_p = translationPose(Vec3(1.05, 0.0, cell::kTableZ_m));
  table.min_m = Vec2(-0.65, -0.75);
  table.max_m = Vec2(0.65, 0.75);
  table.texture.reflectance = kTable;
  s.addPatch(table);

  // The whiteboard on its plane: frame w at its centre, z the up normal, x along base x.
  const force::BoardPlane& pl = scene_.plane;
  const Vec2 c = scene_.board_centre_xy_m;
  const Vec3 z_w = pl.upNormal();
  const Vec3 x_w = Vec3(1.0, 0.0, pl.p1).normalized();
  Mat3 r_w;
  r_w.col(0) = x_w;
  r_w.col(1) = z_w.cross(x_w);
  r_w.col(2) = z_w;
  T_b_w_ = makePose(r_w, Vec3(c.x(), c.y(), pl.height(c.x(), c.y())));
  Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
  for (int k = 0; k < 4; ++k) {
    const Vec2 corner = c + 0.5 * Vec2((k & 1) ? 1 : -1, (k & 2) ? 1 : -1).cwiseProduct(scene_.board_size_m);
    const Vec2 uv = baseToBoard(corner);
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  Patch board;
  board.T_body_p = T_b_w_;
  board.min_m = lo;
  board.max_m = hi;
  board.texture.reflectance = scene_.board_grey;
  for (const Vec2& d : scene_.dots_xy_m) board.texture.addDisc(baseToBoard(d), scene_.dot_radius_m, scene_.dot_grey);
  const double texel = 0.0005;
  ink_.init(static_cast<int>(std::ceil((hi.x() - lo.x()) / texel)), static_cast<int>(std::ceil((hi.y() - lo.y()) / texel)),
            texel, lo);
  board.texture.raster = ink_.layer();
  s.addPatch(board);

  // The pen's holder: a white block, its four black marks on the front face (frame o).
  Texture white;
  white.reflectance = 0.8;
  const Vec3 holder_size(cell::kHolderSize_m, cell::kHolderHeight_m, cell::kHolderSize_m);  // o axes
  const int h = s.addBox(0, T_b_o_ * translationPose(Vec3(0, 0, 0.5 * cell::kHolderSize_m)), holder_size, white);
  Texture& face = s.patch(h + static_cast<int>(BoxFace::kNegZ)).texture;  // face axes (-x_o, y_o)
  for (const Vec2& m : cell::holderMarks()) face.addDisc(Vec2(-m.x(), m.y()), cell::kHolderMarkRadius_m, kBlack);

  // The pen (pen_model.hpp).
  pen_body_ = addPen(&s, T_b_p_, PenErrors{scene_.pen_length_error_m, scene_.pen_width_error_m});

  // The gripper: body with its four dots on the front face (x_g = -35 mm), two fingers, the
  // flange and JR3 above, and the calibration target when mounted.
  gripper_body_ = s.addBody(arm_.toolPose());
  Texture metal;
  metal.reflectance = kWhite;
  const Vec3 box_min = cell::kGripperBoxMin_m, box_max = cell::kGripperBoxMax_m;
  const Vec3 box_c = 0.5 * (box_min + box_max);
  const int g = s.addBox(gripper_body_, translationPose(box_c), box_max - box_min, metal);
  Texture& front = s.patch(g + static_cast<int>(BoxFace::kNegX)).texture;  // face axes (-y_g, z_g)
  for (const Vec3& d : cell::gripperDots())
    front.addDisc(Vec2(-(d.y() - box_c.y()), d.z() - box_c.z()), cell::kDotRadius_m, kBlack);
  Texture finger;
  finger.reflectance = 0.7;
  for (int k = 0; k < 2; ++k)
    finger_first_[k] = s.addBox(gripper_body_, translationPose(Vec3(0, (k ? 1 : -1) * kFingerOpenY, kFingerCentreZ)), kFingerSize, finger);
  Texture wrist;
  wrist.reflectance = 0.75;
  s.addBox(gripper_body_, translationPose(kWristCentre_g), kWristSize, wrist);
  Chessboard cb;
  cb.cols = scene_.target_cols;
  cb.rows = scene_.target_rows;
  cb.square_m = scene_.target_square_m;
  cb.border_m = scene_.target_border_m;
  target_patch_ = s.addChessboardTarget(gripper_body_, scene_.T_g_t, cb, kWhite);
  s.patch(target_patch_).enabled = scene_.target_mounted;
}

void SimCell::setPhase(const char* phase) {
  phase_ = phase != nullptr ? phase : "";
  const bool drawing = std::strcmp(phase_, "draw") == 0;
  const double t = hal::toSeconds(t_ns_);
  if (truth_.first_tick_s < 0.0) truth_.first_tick_s = t;
  if (drawing && !drawing_ && truth_.draw_start_s < 0.0) truth_.draw_start_s = t;
  if (!drawing && drawing_) truth_.draw_end_s = t;
  drawing_ = drawing;
}

bool SimCell::windowActive(FaultKind kind, double t_s, int camera, const FaultSpec** which) const {
  for (const FaultSpec& f : scene_.faults) {
    if (f.kind != kind || t_s < f.from_s || t_s >= f.to_s) continue;
    if (camera != 0 && f.camera != camera) continue;
    if (which != nullptr) *which = &f;
    return true;
  }
  return false;
}

void SimCell::applyInstantFaults(double t_s) {
  for (std::size_t i = 0; i < scene_.faults.size(); ++i) {
    const FaultSpec& f = scene_.faults[i];
    if (fault_done_[i] || t_s < f.t_s) continue;
    switch (f.kind) {
      case FaultKind::kCanLostFrames:
        dev_.bus->dropNextFromMaster(f.count);
        break;
      case FaultKind::kDriveFault:
        dev_.drives[static_cast<std::size_t>(f.joint - 1)]->injectFault(static_cast<std::uint16_t>(f.emcy_code));
        break;
      case FaultKind::kHeartbeatLost:
        dev_.drives[static_cast<std::size_t>(f.joint - 1)]->silenceHeartbeat(true);
        break;
      case FaultKind::kRelayStuck:
        if (dev_.relay != nullptr) dev_.relay->setStuck(true);
        break;
      default:
        continue;  // window faults act where they apply
    }
    fault_done_[i] = 1;
  }
}

void SimCell::updateGripper() {
  const bool closed = dev_.gripper != nullptr && dev_.gripper->closed();
  if (closed == gripper_closed_) return;
  gripper_closed_ = closed;
  const Pose T_b_g = arm_.toolPose();
  for (int k = 0; k < 2; ++k) {
    // Closed, the fingers touch the true pen's sides.
    const double closed_y = 0.5 * (cell::kPenWidth_m + scene_.pen_width_error_m) + 0.004;
    const Vec3 centre(0, (k ? 1 : -1) * (closed ? closed_y : kFingerOpenY), kFingerCentreZ);
    for (int f = 0; f < 6; ++f)
      render_scene_.patch(finger_first_[k] + f).T_body_p = translationPose(centre) * boxFacePose(static_cast<BoxFace>(f), kFingerSize);
  }
  if (closed) {
    if (pen_state_ == PenState::kInGripper) return;
    // The pen is caught when its axis passes between the fingers near the tool centre point
    // and along the tool: it is then held where it is.
    const Pose T_g_p = T_b_g.inverse() * T_b_p_;
    const Vec3 axis = T_g_p.linear().col(2);
    const Vec3 to_tcp = -T_g_p.translation();
    const double s = to_tcp.dot(axis);
    const double lateral = (to_tcp - s * axis).norm();
    const bool along = axis.dot(Vec3(0, 0, -1)) > std::cos(20.0 * kRadPerDeg);
    if (lateral < 0.012 && s > 0.03 && s < penLength() - 0.02 && along) {
      T_g_p_ = T_g_p;
      pen_state_ = PenState::kInGripper;
      tip_prev_b_ = T_b_p_.translation();
      if (!truth_.grasped) {
        truth_.grasped = true;
        truth_.grasp_t_s = hal::toSeconds(t_ns_);
        truth_.T_o_g = T_b_o_.inverse() * T_b_g;
        truth_.T_g_p = T_g_p;
      }
    }
    return;
  }
  if (pen_state_ != PenState::kInGripper) return;
  // Released: back into the holder when the tip is over its hole, else straight down onto the
  // board or the table, standing as it was.
  contact_.update(Vec3(0, 0, 1e3), Vec3::Zero());
  in_contact_ = false;
  const Vec3 tip = T_b_p_.translation();
  const Vec3 hole = penInHolder(scene_, T_b_o_).translation();
  const bool upright = T_b_p_.linear().col(2).z() > std::cos(20.0 * kRadPerDeg);
  if (upright && (tip - hole).head<2>().norm() < 0.006 && tip.z() > hole.z() - 0.005 && tip.z() < hole.z() + 0.06) {
    T_b_p_ = penInHolder(scene_, T_b_o_);
    pen_state_ = PenState::kInHolder;
    return;
  }
  const Vec3 cap = T_b_p_ * Vec3(0, 0, penLength());
  const Vec3 low = tip.z() < cap.z() ? tip : cap;
  const Vec2 rel = low.head<2>() - scene_.board_centre_xy_m;
  const bool on_board = std::abs(rel.x()) < 0.5 * scene_.board_size_m.x() && std::abs(rel.y()) < 0.5 * scene_.board_size_m.y();
  const double floor_z = on_board ? scene_.plane.height(low.x(), low.y()) : cell::kTableZ_m;
  if (low.z() > floor_z) T_b_p_.translation().z() -= low.z() - floor_z;
  pen_state_ = PenState::kLoose;
}

void SimCell::stampInk(const Vec3& tip_b) {
  const Vec2 uv = baseToBoard(tip_b.head<2>());
  if (!stamped_) {
    ink_.stamp(uv, scene_.ink_radius_m, kInkTexel);
    last_stamp_uv_ = uv;
    stamped_ = true;
    return;
  }
  const double d = (uv - last_stamp_uv_).norm();
  if (d < kInkStep_m) return;
  const int n = std::min(64, static_cast<int>(std::ceil(d / kInkStep_m)));
  for (int i = 1; i <= n; ++i) ink_.stamp(last_stamp_uv_ + (uv - last_stamp_uv_) * (double(i) / n), scene_.ink_radius_m, kInkTexel);
  last_stamp_uv_ = uv;
}

// The master's silences (a stalled controller): from its last frame until every drive left
// operation enabled, and the arm's speed meanwhile (TruthLog).
void SimCell::watchSilence(double t_s) {
  const hal::TimeNs last = dev_.bus->lastSendNs();
  const double speed = arm_.jointSpeeds().cwiseAbs().maxCoeff();
  if (last != seen_master_frame_ns_) {
    seen_master_frame_ns_ = last;
    speed_since_frame_ = 0.0;
    silent_ = false;
  }
  speed_since_frame_ = std::max(speed_since_frame_, speed);
  const double tick_s = 1.0 / scene_.rate_hz;
  const double last_s = hal::toSeconds(last);
  bool any_enabled = false;
  for (const hal::FakeCia402Drive* d : dev_.drives) any_enabled = any_enabled || d->state() == cia402::State::kOperationEnabled;
  if (!silent_ && last > 0 && t_s - last_s > 1.5 * tick_s) {
    silent_ = true;
    if (!truth_.silence_seen && any_enabled) {
      truth_.silence_seen = true;
      truth_.silence_last_frame_s = last_s;
      truth_.silence_max_speed_rad_s = speed_since_frame_;
    }
  }
  if (silent_ && truth_.silence_seen && truth_.silence_last_frame_s == last_s) {
    truth_.silence_max_speed_rad_s = std::max(truth_.silence_max_speed_rad_s, speed);
    if (!any_enabled && truth_.silence_all_stopped_s < 0.0) truth_.silence_all_stopped_s = t_s;
  }
}

void SimCell::substep(double t_s, double h) {
  // The drives' power stages hang on the safety relay's contacts.
  if (dev_.relay != nullptr) {
    const bool powered = dev_.relay->contactsClosed(static_cast<hal::TimeNs>(std::llround(t_s * 1e9)));
    for (hal::FakeCia402Drive* d : dev_.drives) d->setPowerStage(powered);
  }
  arm_.advance(h);
  const Pose T_b_g = arm_.toolPose();
  const bool held = pen_state_ == PenState::kInGripper;
  if (held) T_b_p_ = T_b_g * T_g_p_;

  // The pen on the board (2.46) and the ink it leaves.
  Vec3 f_contact_b = Vec3::Zero();
  Vec3 tip_b = T_b_p_.translation();
  if (held) {
    // The board is its rectangle on the plane (2.46 holds over it; beyond its edges there is
    // nothing to press on).
    const Vec2 rel = tip_b.head<2>() - scene_.board_centre_xy_m;
    const bool over_board =
        std::abs(rel.x()) < 0.5 * scene_.board_size_m.x() && std::abs(rel.y()) < 0.5 * scene_.board_size_m.y();
    contact_.update(over_board ? tip_b : Vec3(tip_b.x(), tip_b.y(), 1e3), (tip_b - tip_prev_b_) / h,
                    T_b_p_.linear().col(2));  // the felt's sphere on the board
    tip_prev_b_ = tip_b;
    in_contact_ = contact_.inContact();
    if (in_contact_) {
      // The arm's kinematic error (link lengths, joint zeros) moves the contact points the
      // controller computes off the true board; the plane it estimates is offset by it.
      const Vec3 model_tip_b = (arm_.modelToolPose() * T_g_p_).translation();
      const Vec3 true_tip_b = T_b_p_.translation();
      truth_.model_offset_sum_m += (model_tip_b.z() - scene_.plane.height(model_tip_b)) -
                                   (true_tip_b.z() - scene_.plane.height(true_tip_b));
      ++truth_.model_offset_count;
      f_contact_b = contact_.forceOnTool();
      tip_b = contact_.tip();
      stampInk(tip_b);
      const Vec2 xy = tip_b.head<2>();
      if (truth_.trace_count == 0 || (xy - last_trace_xy_).norm() >= kTraceStep_m) {
        if (truth_.trace_count < truth_.trace.size()) {
          truth_.trace[truth_.trace_count++] = xy;
          last_trace_xy_ = xy;
        } else {
          truth_.trace_full = true;
        }
      }
    } else {
      stamped_ = false;
    }
  }
  truth_.max_force_n = std::max(truth_.max_force_n, contactForce());
  watchSilence(t_s);
  if (drawing_) {
    const double f = contactForce();
    truth_.draw_s += h;
    truth_.draw_f_dt += f * h;
    truth_.draw_f2_dt += f * f * h;
    truth_.draw_f_max = std::max(truth_.draw_f_max, f);
    if (!in_contact_) truth_.draw_lost_s += h;
    if (in_contact_) {
      const Vec3 axis = T_b_p_.linear().col(2), normal = scene_.plane.upNormal();
      const double a = std::atan2(axis.cross(normal).norm(), axis.dot(normal));
      truth_.draw_axis_s += h;
      truth_.draw_axis2_dt += a * a * h;
      truth_.draw_axis_max_rad = std::max(truth_.draw_axis_max_rad, a);
    }
  }
  if (truth_.first_tick_s >= 0.0 && ++force_trace_phase_ >= TruthLog::kForceTraceStep) {
    force_trace_phase_ = 0;
    if (truth_.force_count < truth_.force_trace.size()) {
      truth_.force_trace[truth_.force_count++] = {static_cast<float>(t_s - truth_.first_tick_s),
                                                  static_cast<float>(contactForce())};
    } else {
      truth_.force_full = true;
    }
  }

  // The load on the JR3 (sensor frame s = the flange, axes parallel to g): the contact at the
  // tip, the weight of what hangs below the sensor, a scripted spike.
  const Pose T_g_s = arm_.robot().geometry().T_flange_g.inverse();
  const Pose T_b_s = T_b_g * T_g_s;
  const Vec3 s_b = T_b_s.translation();
  const double m_tool = scene_.tool_mass_kg;
  const Vec3 com_tool_b = T_b_g * Vec3(0, 0, -0.080);
  Vec3 f_b = f_contact_b + Vec3(0, 0, -m_tool * kGravity);
  Vec3 m_b = (tip_b - s_b).cross(f_contact_b) + (com_tool_b - s_b).cross(Vec3(0, 0, -m_tool * kGravity));
  if (held) {
    const Vec3 com_pen = T_b_p_ * Vec3(0, 0, 0.5 * penLength());
    f_b.z() -= kPenMass_kg * kGravity;
    m_b += (com_pen - s_b).cross(Vec3(0, 0, -kPenMass_kg * kGravity));
  }
  if (scene_.target_mounted) {
    const Vec3 com_t = T_b_g * scene_.T_g_t.translation();
    f_b.z() -= kTargetMass_kg * kGravity;
    m_b += (com_t - s_b).cross(Vec3(0, 0, -kTargetMass_kg * kGravity));
  }
  const Mat3 r_s_b = T_b_s.linear().transpose();
  load_force_s_ = r_s_b * f_b;
  load_torque_s_ = r_s_b * m_b;
  const FaultSpec* spike = nullptr;
  if (windowActive(FaultKind::kForceSpike, t_s, 0, &spike)) load_force_s_ += spike->force_n;
  force_model_.advance(load_force_s_, h);
  torque_model_.advance(load_torque_s_, h);
}

void SimCell::poseBodies() {
  render_scene_.setBodyPose(gripper_body_, arm_.toolPose());
  render_scene_.setBodyPose(pen_body_, T_b_p_);
}

void SimCell::renderNow(int k, std::uint64_t seed, MutableGrayView out) {
  poseBodies();
  renderers_[static_cast<std::size_t>(k)]->render(render_scene_, scene_.rig.T_c_b(k), sensor_[static_cast<std::size_t>(k)], seed,
                                                     out);
}

void SimCell::captureFrames(hal::TimeNs t_ns) {
  for (int k = 0; k < 2; ++k) {
    const auto i = static_cast<std::size_t>(k);
    while (phase_ns_[i] + static_cast<hal::TimeNs>(next_frame_[i]) * period_ns_[i] <= t_ns) {
      const std::uint64_t n = next_frame_[i]++;
      const hal::TimeNs stamp = phase_ns_[i] + static_cast<hal::TimeNs>(n) * period_ns_[i];
      const double t_s = hal::toSeconds(stamp);
      SimCamera* cam = dev_.cameras[i];
      if (cam == nullptr || windowActive(FaultKind::kCameraDrop, t_s, k + 1)) continue;  // lost on the way
      const MutableGrayView out = cam->renderTarget();
      renderNow(k, frameSeed(seed_, k, n), out);
      const FaultSpec* occ = nullptr;
      if (windowActive(FaultKind::kCameraOcclusion, t_s, k + 1, &occ)) {
        // Something grey and unlit (a sleeve) in front of the lens.
        const int x0 = std::min(occ->rect_px[0], out.width), x1 = std::min(occ->rect_px[2], out.width);
        const int y0 = std::min(occ->rect_px[1], out.height), y1 = std::min(occ->rect_px[3], out.height);
        for (int y = y0; y < y1; ++y) std::memset(out.row(y) + x0, 95, static_cast<std::size_t>(x1 - x0));
      }
      cam->publish(stamp, static_cast<std::uint32_t>(n + 1), stamp + latency_ns_[i]);
    }
  }
}

void SimCell::serveWrench(double t_s, int samples) {
  // A frozen DSP computes nothing: its counter and its registers keep their last values.
  if (windowActive(FaultKind::kJr3Frozen, t_s)) return;
  dev_.jr3->advanceSamples(static_cast<std::uint64_t>(samples));  // one per substep: 8 kHz
  const bool nan = windowActive(FaultKind::kWrenchNan, t_s);
  const Vec3 bias = scene_.force_bias_n;
  for (int c = 0; c < hal::kJr3FilterCount; ++c) {
    Vec3 f, m;
    if (nan) {
      f.setConstant(std::numeric_limits<double>::quiet_NaN());
      m = f;
    } else {
      f = force_model_.stage(c) + bias;
      m = torque_model_.stage(c);
      for (int a = 0; a < 3; ++a) {
        f[a] += scene_.force_noise_n * noise_.normal();
        m[a] += scene_.torque_noise_nm * noise_.normal();
      }
    }
    dev_.jr3->setChannelWrench(c, f, m);
  }
}

void SimCell::advanceTo(hal::TimeNs t_ns) {
  if (started_ && t_ns <= t_ns_) return;
  const hal::TimeNs t0 = started_ ? t_ns_ : t_ns;
  started_ = true;
  applyInstantFaults(hal::toSeconds(t0));
  updateGripper();
  const hal::TimeNs span = t_ns - t0;
  int n = 0;
  if (span > 0) {
    n = std::max(1, static_cast<int>(std::ceil(hal::toSeconds(span) / kSubstep_s - 1e-9)));
    const double h = hal::toSeconds(span) / n;
    for (int i = 1; i <= n; ++i) {
      const hal::TimeNs t_i = t0 + span * i / n;
      if (dev_.clock != nullptr) dev_.clock->enterStep(t_i);
      substep(hal::toSeconds(t_i), h);
      captureFrames(t_i);
      if (i < n) dev_.bus->advance(t_i);  // heartbeats and watchdogs at their own times
    }
  } else {
    captureFrames(t_ns);
  }
  t_ns_ = t_ns;
  arm_.report();
  serveWrench(hal::toSeconds(t_ns), n);
  applyInstantFaults(hal::toSeconds(t_ns));
  dev_.bus->advance(t_ns);
  if (dev_.clock != nullptr) dev_.clock->leaveStep();
}

}  // namespace vgfc::sim
