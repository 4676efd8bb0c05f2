#include "calib/target.hpp"

namespace vgfc::calib {

std::vector<Vec3> modelPoints(const ChessboardTarget& target) {
  std::vector<Vec3> m;
  m.reserve(target.corners());
  for (int r = 0; r < target.rows; ++r)
    for (int c = 0; c < target.cols; ++c) m.emplace_back(c * target.square_m, r * target.square_m, 0.0);
  return m;
}

}  // namespace vgfc::calib
