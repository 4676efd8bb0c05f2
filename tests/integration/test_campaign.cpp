// The randomised campaign's subset (tools/campaign, docs/results.md): five scenes drawn by the
// campaign's seed 1, each with the arm's joint zeros and links, the pen's length, width and
// grasp offset, the board's tilt (up to 10 deg in any direction) and greys off the
// controller's model, on one rig whose lenses (k1 = -0.3 and +0.3) are calibrated as `make run`
// does (the calibrate mission, vgfc-calibrate --skew; once, --one-rig, to stay cheap):
// every scene completes within 1.5 x the default bounds, the campaign's rule for each of its
// scenes (its other rule, 90 % within the bounds themselves, is a rate over the 50; here the
// count is printed). The contact's stiffness, the robot's lag and the cameras'
// exposure, vignetting and defocus stay the model's here (--fix force,light).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace {

std::vector<std::vector<std::string>> readCsvRows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(Campaign, FiveRandomWorldsCompleteWithinTheBounds) {
  ASSERT_EQ(access("build/sim/vgfc", X_OK), 0) << "build/sim/vgfc is not built (make all)";
  char tmp[] = "/tmp/vgfc-campaign-XXXXXX";
  ASSERT_NE(mkdtemp(tmp), nullptr);
  const std::string out = tmp;
  const std::string cmd = "tools/campaign --n 5 --seed 1 --one-rig --fix force,light --jobs 2 --out " + out + " > " + out + "/campaign.log 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream md(out + "/campaign.md");
  std::stringstream table;
  table << md.rdbuf();
  std::printf("%s\n", table.str().c_str());
  // tools/campaign exits 1 when fewer than 90 % meet the bounds: only its table counts here.
  EXPECT_LE(WEXITSTATUS(rc), 1) << "tools/campaign failed: " << out;
  const auto rows = readCsvRows(out + "/campaign.csv");
  ASSERT_EQ(rows.size(), 6u) << "a header and five scenes";
  const auto& header = rows[0];
  int stage = -1, in1 = -1, in15 = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    if (header[i] == "stage") stage = i;
    if (header[i] == "within_1x") in1 = i;
    if (header[i] == "within_1.5x") in15 = i;
  }
  ASSERT_GE(stage, 0);
  ASSERT_GE(in1, 0);
  ASSERT_GE(in15, 0);
  int ok1 = 0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r][static_cast<std::size_t>(stage)], "done") << rows[r][0];
    EXPECT_EQ(rows[r][static_cast<std::size_t>(in15)], "True") << rows[r][0];
    ok1 += rows[r][static_cast<std::size_t>(in1)] == "True";
  }
  std::printf("[campaign] %d of 5 within the default bounds, 5 of 5 required within 1.5 x\n", ok1);
}

}  // namespace
