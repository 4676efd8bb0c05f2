// The dataset's images (io/dataset.hpp) as 8-bit grey: PGM by io/pgm, PNG and JPEG (grey or
// colour, 8 or 16 bits) through OpenCV's imgcodecs, colour converted to grey (cv::COLOR_BGR2GRAY),
// 16 bits scaled to 8. An unreadable file is an IoError naming it. Host code.
#pragma once

#include <string>

#include "io/pgm.hpp"

namespace vgfc::calib {

io::PgmImage readGrayImage(const std::string& path);

}  // namespace vgfc::calib
