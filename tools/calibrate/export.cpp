#include "tools/calibrate/export.hpp"

#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "io/error.hpp"
#include "io/file.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

cv::Mat mat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

Eigen::MatrixXd eig(const cv::Mat& m) {
  Eigen::MatrixXd out(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) out(r, c) = m.at<double>(r, c);
  return out;
}

Eigen::Matrix<double, 1, 5> distortion(const Camera& c) {
  Eigen::Matrix<double, 1, 5> d;
  d << c.k1, c.k2, c.p1, c.p2, c.k3;
  return d;
}

std::string yamlData(const Eigen::MatrixXd& m) {
  std::string s = "[";
  char buf[40];
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) {
      std::snprintf(buf, sizeof buf, "%s%.12g", r + c == 0 ? "" : ", ", m(r, c));
      s += buf;
    }
  return s + "]";
}

std::string rosMatrix(const char* name, const Eigen::MatrixXd& m) {
  return std::string(name) + ":\n  rows: " + std::to_string(m.rows()) + "\n  cols: " + std::to_string(m.cols()) +
         "\n  data: " + yamlData(m) + "\n";
}

std::string cameraInfo(const std::string& name, const io::CalibrationFile& c, const Camera& cam, const Mat3& rect,
                       const Eigen::Matrix<double, 3, 4>& proj) {
  return "image_width: " + std::to_string(c.rig.width) + "\nimage_height: " + std::to_string(c.rig.height) +
         "\ncamera_name: " + name + "\n" + rosMatrix("camera_matrix", cam.K) + "distortion_model: plumb_bob\n" +
         rosMatrix("distortion_coefficients", distortion(cam)) + rosMatrix("rectification_matrix", rect) +
         rosMatrix("projection_matrix", proj);
}

void write(const std::string& path, const std::string& bytes) { io::writeFileAtomic(path, bytes); }

void pose(cv::FileStorage& fs, const std::string& r, const std::string& t, const Pose& p) {
  fs << r << mat(p.linear());
  fs << t << mat(p.translation());
}

}  // namespace

void exportCalibration(const std::string& dir, const io::CalibrationFile& c) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw io::IoError(dir + ": cannot create the export directory: " + ec.message());
  try {
    for (int k = 0; k < c.cameras; ++k) {
      cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
      fs << "image_width" << c.rig.width << "image_height" << c.rig.height;
      fs << "camera_matrix" << mat(c.rig.cam[k].K) << "distortion_coefficients" << mat(distortion(c.rig.cam[k]));
      fs << "distortion_model" << toString(c.distortion_model);
      write(dir + "/cam" + std::to_string(k + 1) + ".yaml", fs.releaseAndGetString());
    }
    std::array<Mat3, 2> rect{Mat3::Identity(), Mat3::Identity()};
    std::array<Eigen::Matrix<double, 3, 4>, 2> proj;
    for (int k = 0; k < 2; ++k) proj[k] << c.rig.cam[k].K, Vec3::Zero();
    if (c.cameras == 2) {
      const Pose c2c1 = c.rig.T_c1_c2.inverse();  // OpenCV's R, T: camera 1 -> camera 2
      const Mat3 R = c2c1.linear();
      const Vec3 T = c2c1.translation();
      const Mat3 E = skew(T) * R;
      const Mat3 F = c.rig.cam[1].K.inverse().transpose() * E * c.rig.cam[0].K.inverse();
      cv::Mat r1, r2, p1, p2, q;
      cv::stereoRectify(mat(c.rig.cam[0].K), mat(distortion(c.rig.cam[0])), mat(c.rig.cam[1].K), mat(distortion(c.rig.cam[1])),
                        cv::Size(c.rig.width, c.rig.height), mat(R), mat(T), r1, r2, p1, p2, q);
      rect = {eig(r1), eig(r2)};
      proj = {eig(p1), eig(p2)};
      cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
      fs << "image_width" << c.rig.width << "image_height" << c.rig.height;
      for (int k = 0; k < 2; ++k)
        fs << "camera_matrix_" + std::to_string(k + 1) << mat(c.rig.cam[k].K) << "distortion_coefficients_" + std::to_string(k + 1)
           << mat(distortion(c.rig.cam[k]));
      fs << "R" << mat(R) << "T" << mat(T) << "E" << mat(E) << "F" << mat(F);
      fs << "R1" << r1 << "R2" << r2 << "P1" << p1 << "P2" << p2 << "Q" << q;
      write(dir + "/stereo.yaml", fs.releaseAndGetString());
    }
    if (hasRobot(c.mode)) {
      cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
      if (c.mode == RigMode::kEyeInHand) {
        pose(fs, "R_cam2gripper", "t_cam2gripper", c.T_c1_g.inverse());
        pose(fs, "R_target2base", "t_target2base", c.T_b_t);
      } else {
        pose(fs, "R_cam2base", "t_cam2base", c.rig.T_c1_b.inverse());
        pose(fs, "R_target2gripper", "t_target2gripper", c.T_t_g.inverse());
      }
      write(dir + "/hand_eye.yaml", fs.releaseAndGetString());
    }
    for (int k = 0; k < c.cameras; ++k) {
      const std::string name = "cam" + std::to_string(k + 1);
      write(dir + "/" + name + "_camera_info.yaml", cameraInfo(name, c, c.rig.cam[k], rect[k], proj[k]));
    }
  } catch (const cv::Exception& e) {
    throw io::IoError(dir + ": OpenCV cannot write the export: " + e.what());
  }
}

}  // namespace vgfc::calib
