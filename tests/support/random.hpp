// Seeded random geometry for tests: rotations, poses, points.
#pragma once

#include <random>

#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::test {

class Rng {
 public:
  explicit Rng(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  double normal(double sigma = 1.0) { return std::normal_distribution<double>(0.0, sigma)(gen_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }
  Vec3 unitVector() {
    Vec3 v(normal(), normal(), normal());
    return v.normalized();
  }
  // A rotation uniformly distributed on SO(3) (a normalised Gaussian quaternion).
  Mat3 rotation() {
    Eigen::Quaterniond q(normal(), normal(), normal(), normal());
    return q.normalized().toRotationMatrix();
  }
  Vec3 box(double half) { return Vec3(uniform(-half, half), uniform(-half, half), uniform(-half, half)); }
  Pose pose(double half_extent_m) { return makePose(rotation(), box(half_extent_m)); }
  std::mt19937& engine() { return gen_; }

 private:
  std::mt19937 gen_;
};

}  // namespace vgfc::test
