#include "markerless/pipeline/experiment.h"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace markerless {
namespace {

ExperimentRun MakeRun(const std::string& motion, std::uint64_t seed, double mpjpe, double worst_frame,
                  int over) {
  ExperimentRun run;
  run.motion = motion;
  run.body = "makehuman:proxy741";
  run.schedule = "hierarchical";
  run.seed = seed;
  run.frames = 100;
  run.mpjpe_mm = mpjpe;
  run.root_aligned_mm = mpjpe + 1;
  run.orientation_deg = 5;
  run.max_frame_mm = worst_frame;
  run.frames_over_100mm = over;
  run.fps = 12;
  return run;
}

TEST(ExperimentTable, PerMotionMeanStdWorstSeedWorstFrameAndAll) {
  const std::vector<ExperimentRun> runs = {MakeRun("13_17", 1, 30, 80, 0), MakeRun("13_17", 2, 50, 120, 3),
                                           MakeRun("07_05", 1, 20, 60, 0)};
  const std::string table = ExperimentTable(runs);
  // Header, rule, two motions, one "all" row.
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 5) << table;
  EXPECT_NE(table.find("worst seed [mm]"), std::string::npos);
  // 13_17: mean 40 +- 10 (population std), worst seed 50, worst frame 120, 3 of 200 frames.
  EXPECT_NE(table.find("| 13_17 | makehuman:proxy741 | hierarchical | 2 | 200 | 40.0 ± 10.0 | 50.0 |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| 120.0 | 3 (1.5 %) |"), std::string::npos) << table;
  EXPECT_NE(table.find("| **all** | makehuman:proxy741 | hierarchical | 2 | 300 |"), std::string::npos)
      << table;
}

TEST(AccuracySetMotions, WalksAndVariedMotionsJumpingJacksWithoutItsTPose) {
  const std::vector<ExperimentMotion> motions = AccuracySetMotions("/data");
  ASSERT_EQ(motions.size(), 9u);
  std::vector<std::string> names;
  for (const ExperimentMotion& m : motions) names.push_back(m.name);
  EXPECT_EQ(names, (std::vector<std::string>{"07_05", "16_24", "16_25", "05_02", "10_05", "13_17",
                                             "02_06", "64_01", "13_29"}));
  const ExperimentMotion& jacks = motions.back();
  EXPECT_TRUE(jacks.skeleton.empty());  // a BVH motion
  EXPECT_EQ(jacks.motion.extension(), ".bvh");
  EXPECT_EQ(jacks.source_frames, "1:");
  for (std::size_t i = 0; i + 1 < motions.size(); ++i) {
    EXPECT_EQ(motions[i].motion.extension(), ".amc") << motions[i].name;
    EXPECT_EQ(motions[i].skeleton.extension(), ".asf") << motions[i].name;
    EXPECT_TRUE(motions[i].source_frames.empty());
  }
}

}  // namespace
}  // namespace markerless
