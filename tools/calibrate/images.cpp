#include "tools/calibrate/images.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/error.hpp"

namespace vgfc::calib {

io::PgmImage readGrayImage(const std::string& path) {
  std::string ext = path.substr(path.find_last_of('.') + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == "pgm") return io::readPgm(path);
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (img.empty()) throw io::IoError(path + ": cannot open or decode (expected a PNG or JPEG image)");
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    else if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
    if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 257.0);
    if (img.type() != CV_8UC1) throw io::IoError(path + ": expected an 8- or 16-bit grey or colour image");
  } catch (const cv::Exception& e) {
    throw io::IoError(path + ": OpenCV cannot read it: " + e.what());
  }
  io::PgmImage out;
  out.width = img.cols;
  out.height = img.rows;
  out.pixels.resize(static_cast<std::size_t>(img.cols) * img.rows);
  for (int y = 0; y < img.rows; ++y) std::memcpy(out.pixels.data() + static_cast<std::size_t>(y) * img.cols, img.ptr(y), img.cols);
  return out;
}

}  // namespace vgfc::calib
