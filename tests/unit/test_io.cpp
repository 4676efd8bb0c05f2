// src/io: PGM, JSON helpers, atomic writes, the calibration dataset, recorded frame sequences
// and calib.json: round trips and every bad input named by file and line or key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "calib/thesis_rig.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "io/frame_sequence.hpp"
#include "io/json.hpp"
#include "io/pgm.hpp"
#include "io/png.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"

namespace vgfc::io {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/vgfc-test-io.XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string path;
};

// The message of the IoError `f` throws ("" if none).
template <class F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

PgmImage gradient(int w, int h) {
  PgmImage img;
  img.width = w;
  img.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.pixels.push_back(static_cast<std::uint8_t>((x * 7 + y * 13) & 255));
  return img;
}

TEST(IoPgm, RoundTripsAndReadsCommentsInTheHeader) {
  TempDir d;
  const PgmImage img = gradient(37, 21);
  writePgm(d.path + "/a.pgm", img.view());
  const PgmImage back = readPgm(d.path + "/a.pgm");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.pixels, img.pixels);
  const PgmImage c = parsePgm(std::string("P5\n# made by hand\n2 1 # w h\n255\n") + "\x01\x02", "c.pgm");
  EXPECT_EQ(c.pixels, (std::vector<std::uint8_t>{1, 2}));
}

// The checksums against their published check values; the PNG against OpenCV's decoder
// (libpng), on an image larger than one stored deflate block.
TEST(IoPng, ChecksumsAndOpenCvDecodesTheImage) {
  const std::string check = "123456789";
  EXPECT_EQ(io::crc32(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()), 0xCBF43926u);
  const std::string wiki = "Wikipedia";
  EXPECT_EQ(io::adler32(reinterpret_cast<const std::uint8_t*>(wiki.data()), wiki.size()), 0x11E60398u);
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{320, 240}, std::pair{37, 5}}) {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
    std::mt19937 gen(static_cast<unsigned>(w * 1000 + h));
    for (auto& b : rgb) b = static_cast<std::uint8_t>(gen() & 0xFF);
    const std::string png = io::encodePngRgb(rgb.data(), w, h);
    const cv::Mat m = cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<char*>(png.data())), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(m.cols, w);
    ASSERT_EQ(m.rows, h);
    ASSERT_EQ(m.channels(), 3);
    int wrong = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)  // OpenCV orders BGR
          wrong += m.at<cv::Vec3b>(y, x)[2 - c] != rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c];
    EXPECT_EQ(wrong, 0) << w << " x " << h;
  }
}

TEST(IoPgm, CorruptFilesAreNamedErrors) {
  const std::string good = encodePgm(gradient(8, 4).view());
  EXPECT_TRUE(contains(errorOf([&] { parsePgm(good.substr(0, good.size() - 5), "cam1/003.pgm"); }),
                       "cam1/003.pgm: truncated PGM: 8x4 needs 32 pixel bytes, found 27"));
  EXPECT_TRUE(contains(errorOf([&] { parsePgm("P2\n8 4\n255\n", "x.pgm"); }), "x.pgm: not a binary PGM"));
  EXPECT_TRUE(contains(errorOf([&] { parsePgm("P5\n8 4\n65535\n", "x.pgm"); }), "maxval 65535 is not 8-bit"));
  EXPECT_TRUE(contains(errorOf([&] { parsePgm("P5\n8", "x.pgm"); }), "x.pgm: truncated PGM header"));
  EXPECT_TRUE(contains(errorOf([&] { parsePgm("P5\nab 4 255\n", "x.pgm"); }), "expected the width"));
  EXPECT_TRUE(contains(errorOf([&] { readPgm("/nonexistent/cam2/001.pgm"); }), "/nonexistent/cam2/001.pgm: cannot open"));
}

TEST(IoFile, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  TempDir d;
  const std::string p = d.path + "/calib.json";
  writeFileAtomic(p, "old");
  writeFileAtomic(p, "new contents");
  EXPECT_EQ(readFile(p), "new contents");
  int files = 0;
  for (const auto& e : fs::directory_iterator(d.path)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
  EXPECT_TRUE(contains(errorOf([&] { writeFileAtomic(d.path + "/no/such/dir/x", "y"); }), "/no/such/dir/x"));
}

TEST(IoJson, ErrorsNameTheFileAndTheKey) {
  const Json j = parseJson(R"({"rig": {"K1": [[1, 0, 2], [0, 1, 3]], "T": [[1,0,0,0],[0,2,0,0],[0,0,1,0],[0,0,0,1]],
                                  "x": "a", "n": 1.5}})", "scene.json");
  const JsonWhere rig = JsonWhere{"scene.json", ""} / "rig";
  EXPECT_EQ(errorOf([&] { readMat3(j["rig"]["K1"], rig / "K1"); }),
            "scene.json: rig.K1: expected a 3x3 matrix as 3 rows of 3 numbers");
  EXPECT_TRUE(contains(errorOf([&] { readPose(j["rig"]["T"], rig / "T"); }), "scene.json: rig.T: the rotation block"));
  EXPECT_EQ(errorOf([&] { readNumber(j["rig"]["x"], rig / "x"); }), "scene.json: rig.x: expected a number, got \"a\"");
  EXPECT_EQ(errorOf([&] { readInt(j["rig"]["n"], rig / "n"); }), "scene.json: rig.n: expected an integer, got 1.5");
  EXPECT_EQ(errorOf([&] { member(j["rig"], "K2", rig); }), "scene.json: rig.K2: missing key");
  EXPECT_TRUE(contains(errorOf([&] { checkKeys(j["rig"], {"K1", "T", "x"}, rig); }), "scene.json: rig.n: unknown key"));
  EXPECT_TRUE(contains(errorOf([&] { parseJson("{\n \"a\": 1,\n}", "bad.json"); }), "bad.json: invalid JSON"));
  EXPECT_TRUE(contains(errorOf([&] { parseJson("{\n \"a\": 1,\n}", "bad.json"); }), "line 3"));
}

TEST(IoDataset, WriterAndReaderRoundTrip) {
  TempDir d;
  const std::string dir = d.path + "/dataset";
  const calib::ChessboardTarget t{9, 6, 0.02};
  const std::vector<Pose> poses = calib::thesisStudyPoses();
  {
    DatasetWriter w(dir, t);
    for (std::size_t i = 0; i < poses.size(); ++i) w.add(static_cast<int>(i), poses[i], gradient(24, 16).view(), gradient(16, 24).view());
    EXPECT_FALSE(fs::exists(dir));  // nothing visible before commit
    w.commit();
  }
  EXPECT_FALSE(fs::exists(dir + ".partial"));
  const Dataset ds = readDataset(dir);
  EXPECT_EQ(ds.target.cols, 9);
  EXPECT_EQ(ds.target.rows, 6);
  EXPECT_DOUBLE_EQ(ds.target.square_m, 0.02);
  ASSERT_EQ(ds.poses.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(ds.poses[i].index, static_cast<int>(i));
    EXPECT_LT((ds.poses[i].T_b_g.matrix() - poses[i].matrix()).norm(), 1e-12);
  }
  EXPECT_EQ(readDatasetImage(ds, 1, 3).width, 16);
  EXPECT_EQ(datasetImageName(0, 7), "cam1/007.pgm");
  EXPECT_TRUE(contains(errorOf([&] { DatasetWriter again(dir, t); }), "already exists"));
  { DatasetWriter abandoned(d.path + "/other", t); }
  EXPECT_FALSE(fs::exists(d.path + "/other.partial"));
  EXPECT_FALSE(fs::exists(d.path + "/other"));
}

TEST(IoDataset, MalformedPosesAndTargetNameFileAndLine) {
  const std::string h = std::string(kPosesHeader) + "\n";
  const std::string row = "0,1,0,0,0,1,0,0,0,1,0.1,0.2,0.3\n";
  EXPECT_EQ(errorOf([&] { parsePosesCsv(h + row + "1,1,0,0,0,1,0,0,0,1,nan,0.2,0.3\n", "d/poses.csv"); }),
            "d/poses.csv:3: field 'tx' is not a finite number ('nan')");
  EXPECT_EQ(errorOf([&] { parsePosesCsv(h + "2,1,0,0,0,1,0\n", "d/poses.csv"); }),
            "d/poses.csv:2: expected 13 comma-separated fields, found 7");
  EXPECT_TRUE(contains(errorOf([&] { parsePosesCsv("idx,a\n", "d/poses.csv"); }), "d/poses.csv:1: expected the header"));
  EXPECT_EQ(errorOf([&] { parsePosesCsv(h + row + row, "d/poses.csv"); }), "d/poses.csv:3: index 0 appears twice");
  EXPECT_TRUE(contains(errorOf([&] { parsePosesCsv(h + "0,1,0,0,0,2,0,0,0,1,0,0,0\n", "p.csv"); }), "p.csv:2: r11..r33 are not a rotation"));
  EXPECT_TRUE(contains(errorOf([&] { parsePosesCsv(h + "0,1,0,0,0,1,0,0,0,1,x1,0,0\n", "p.csv"); }), "field 'tx'"));
  EXPECT_EQ(parsePosesCsv(h + row + "\n", "p.csv").size(), 1u);
  EXPECT_TRUE(contains(errorOf([&] { parseTargetJson(R"({"inner_corners": [8], "square_m": 0.02})", "t.json"); }),
                       "t.json: inner_corners: expected [cols, rows]"));
  EXPECT_TRUE(contains(errorOf([&] { parseTargetJson(R"({"inner_corners": [8, 6], "square_m": -1})", "t.json"); }),
                       "t.json: square_m"));
  EXPECT_TRUE(contains(errorOf([&] { parseTargetJson(R"({"inner_corners": [8, 6]})", "t.json"); }), "t.json: square_m: missing key"));
  EXPECT_TRUE(contains(errorOf([&] { parseTargetJson(R"({"inner_corners": [8, 6], "square_m": 0.02, "x": 1})", "t.json"); }),
                       "t.json: x: unknown key"));
}

TEST(IoFrameSequence, WriterAndReaderRoundTrip) {
  TempDir d;
  const std::string dir = d.path + "/frames";
  test::Rng rng(91);
  std::vector<std::uint32_t> sequences;
  std::vector<std::int64_t> stamps;
  std::uint32_t seq = 4000000000u;  // near the counter's wrap
  std::int64_t stamp = 9'000'000'000'000'000'000;
  {
    FrameSequenceWriter w(dir);
    for (int i = 0; i < 12; ++i) {
      seq += static_cast<std::uint32_t>(rng.integer(1, 3));
      stamp += rng.integer(1, 50'000'000);
      sequences.push_back(seq);
      stamps.push_back(stamp);
      w.add(gradient(16 + i, 8).view(), seq, stamp);
    }
    EXPECT_FALSE(fs::exists(dir));  // nothing visible before commit
    EXPECT_EQ(w.count(), 12);
    w.commit();
  }
  EXPECT_FALSE(fs::exists(dir + ".partial"));
  const std::vector<FrameRecord> frames = readFrameSequence(dir);
  ASSERT_EQ(frames.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    const FrameRecord& f = frames[static_cast<std::size_t>(i)];
    EXPECT_EQ(f.frame, i);
    EXPECT_EQ(f.file, frameFileName(i));
    EXPECT_EQ(f.sequence, sequences[static_cast<std::size_t>(i)]);
    EXPECT_EQ(f.stamp_ns, stamps[static_cast<std::size_t>(i)]);
    const PgmImage img = readPgm(dir + "/" + f.file);
    EXPECT_EQ(img.width, 16 + i);
    EXPECT_EQ(img.pixels, gradient(16 + i, 8).pixels);
  }
  EXPECT_EQ(frameFileName(42), "000042.pgm");
  EXPECT_TRUE(contains(errorOf([&] { FrameSequenceWriter again(dir); }), "already exists"));
  { FrameSequenceWriter abandoned(d.path + "/other"); }
  EXPECT_FALSE(fs::exists(d.path + "/other.partial"));
  EXPECT_FALSE(fs::exists(d.path + "/other"));
}

TEST(IoFrameSequence, MalformedFramesCsvNamesFileAndLine) {
  const std::string h = std::string(kFramesHeader) + "\n";
  EXPECT_EQ(errorOf([&] { parseFramesCsv(h + "0,000000.pgm,7\n", "r/frames.csv"); }),
            "r/frames.csv:2: expected 4 comma-separated fields, found 3");
  EXPECT_EQ(errorOf([&] { parseFramesCsv(h + "0,000000.pgm,7,-5\n", "r/frames.csv"); }),
            "r/frames.csv:2: field 'stamp_ns' must be an integer in [0, 9223372036854775807], found '-5'");
  EXPECT_EQ(errorOf([&] { parseFramesCsv(h + "1,000001.pgm,7,5\n", "r/frames.csv"); }),
            "r/frames.csv:2: frame 1 out of order (expected 0)");
  EXPECT_EQ(errorOf([&] { parseFramesCsv(h + "0,a.pgm,7,5\n", "r/frames.csv"); }),
            "r/frames.csv:2: file 'a.pgm' is not frame 0's (000000.pgm)");
  EXPECT_TRUE(contains(errorOf([&] { parseFramesCsv("frame,file\n", "r/frames.csv"); }), "r/frames.csv:1: expected the header"));
  EXPECT_EQ(parseFramesCsv(h + "0,000000.pgm,1,2\r\n\n", "r/frames.csv").size(), 1u);
}

TEST(IoCalibFile, RoundTripsEveryKey) {
  TempDir d;
  CalibrationFile c;
  const calib::SystemParameters rig = calib::thesisRig();
  c.rig.cam[0] = rig.cam[0];
  c.rig.cam[1] = rig.cam[1];
  c.rig.cam[1].k1 = -0.1;
  c.rig.cam[1].k2 = 0.02;
  c.rig.T_c1_b = rig.T_c1_b;
  c.rig.T_c1_c2 = rig.T_c1_c2;
  c.rig.width = 320;
  c.rig.height = 240;
  c.T_t_g = rig.T_t_g;
  c.rms_px = 0.123;
  c.poses_used = {0, 1, 2, 5};
  c.sigma.cam[0](3) = 4.5;
  c.sigma.hand_eye.translation_m = Vec3(0.004, 0.003, 0.005);
  c.sigma.target.rotation_rad = Vec3(1e-4, 2e-4, 3e-4);
  writeCalibration(d.path + "/calib.json", c);
  const CalibrationFile b = readCalibration(d.path + "/calib.json");
  EXPECT_LT((b.rig.cam[0].K - c.rig.cam[0].K).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(b.rig.cam[1].k1, -0.1);
  EXPECT_DOUBLE_EQ(b.rig.cam[1].k2, 0.02);
  EXPECT_LT((b.rig.T_c1_b.matrix() - c.rig.T_c1_b.matrix()).norm(), 1e-12);
  EXPECT_LT((b.rig.T_c1_c2.matrix() - c.rig.T_c1_c2.matrix()).norm(), 1e-12);
  EXPECT_LT((b.T_t_g.matrix() - c.T_t_g.matrix()).norm(), 1e-12);
  EXPECT_EQ(b.rig.width, 320);
  EXPECT_EQ(b.poses_used, c.poses_used);
  EXPECT_DOUBLE_EQ(b.rms_px, 0.123);
  EXPECT_DOUBLE_EQ(b.sigma.cam[0](3), 4.5);
  EXPECT_DOUBLE_EQ(b.sigma.hand_eye.translation_m.z(), 0.005);
  EXPECT_DOUBLE_EQ(b.sigma.target.rotation_rad.y(), 2e-4);
  // The original keys alone (no sigma, distortion or image size) are enough to read.
  Json j = parseJson(encodeCalibration(c), "x");
  j.erase("sigma");
  j.erase("dist1");
  j.erase("image_size");
  EXPECT_NO_THROW(parseCalibration(j.dump(), "min.json"));
  j["K1"][1][0] = 0.5;
  EXPECT_TRUE(contains(errorOf([&] { parseCalibration(j.dump(), "c.json"); }), "c.json: K1: expected an intrinsic matrix"));
  j.erase("K1");
  EXPECT_EQ(errorOf([&] { parseCalibration(j.dump(), "c.json"); }), "c.json: K1: missing key");
}

}  // namespace
}  // namespace vgfc::io
