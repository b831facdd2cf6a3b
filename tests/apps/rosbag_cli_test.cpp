// `linework dataset export --format rosbag` and `linework dataset import --format rosbag`
// as a user runs them, and issue 21's "Done when": the committed sample
// datasets/samples/default_sweep (21 gray stereo frames) exported to a bag and imported
// back, with every ground-truth pose name, gives the same `linework replay` and
// `linework eval` figures as the sample itself.
//
// What the round trip keeps: the images byte for byte, the calibration (the bag's
// CameraInfo carries the file's K, D, R1/P1, R2/P2 to 17 digits), the stamps to 1 ns,
// and the ground truth to ~1 ulp (each pose goes through a quaternion once more). So the
// tracker sees the same images from a start pose 1 ulp away, and the errors are computed
// against truth 1 ulp away: at ~2 m, 1 ulp is ~4e-16 m = 4e-13 mm, and the rotation ~1e-14
// deg. The figures must therefore agree to the 4 significant digits `linework eval`
// prints (asserted on its summary line, exactly), and in report.json to 1e-9 mm / deg:
// 1000 times the round-off above, and a million times below the smallest real change
// (a frame, a pose name or a stamp mixed up moves the errors by >= 1e-3 mm).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <support/cli.hpp>
#include <support/files.hpp>
#include <utility>
#include <vector>

#include <linework/datasets/dataset.hpp>
#include <linework/datasets/estimates.hpp>

namespace ld = linework::datasets;
namespace lt = linework::testing;
using ::testing::HasSubstr;

namespace {

const std::string kSample = std::string(LINEWORK_SOURCE_DIR) + "/datasets/samples/default_sweep";
const std::string kTopics =
    " --left-topic /linework/left/image_raw --right-topic /linework/right/image_raw"
    " --camera-info-topics /linework/left/camera_info,/linework/right/camera_info";

// The line of `out` that starts with `prefix` ("" if none).
std::string lineStarting(const std::string& out, const std::string& prefix) {
  for (std::size_t at = 0; at < out.size();) {
    const std::size_t end = out.find('\n', at);
    const std::string line = out.substr(at, end == std::string::npos ? end : end - at);
    if (line.rfind(prefix, 0) == 0) return line;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return "";
}

// `--gt-topic /linework/groundtruth/N --gt-frame N` for every pose name N of the sample
// (they are all valid ROS names, so the export's topics are those).
std::string everyTruthTopic(const ld::Dataset& ds, std::size_t& names) {
  std::set<std::string> seen;
  std::string args;
  for (const ld::PoseSample& s : ds.groundTruthPoses()) {
    if (!seen.insert(s.name).second) continue;
    args += " --gt-topic /linework/groundtruth/" + s.name + " --gt-frame " + s.name;
  }
  names = seen.size();
  return args;
}

}  // namespace

TEST(RosbagCli, SampleThroughABagGivesTheSameReplayAndEval) {
  const std::filesystem::path dir = lt::testTempDir();
  const std::string bag = (dir / "sweep.bag").string();
  const auto exp = lt::runLinework("dataset export --format rosbag " + kSample + " --out " + bag);
  ASSERT_EQ(exp.status, 0) << exp.output;
  EXPECT_THAT(exp.output,
              HasSubstr("wrote 21 frames of " + kSample + " to " + bag +
                        " (441 ground-truth poses, 126 points; topics under /linework)"));

  const ld::Dataset sample = ld::Dataset::open(kSample);
  std::size_t names = 0;
  const std::string truth = everyTruthTopic(sample, names);
  EXPECT_EQ(names, 21u);
  const std::string back = (dir / "back").string();
  const auto imp = lt::runLinework("dataset import --format rosbag " + bag + kTopics + truth +
                                   " --max-skew 0 --out " + back);
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_THAT(imp.output, HasSubstr("imported 21 stereo frames from " + bag +
                                    " (0 left and 0 right images unpaired within 0 s, "
                                    "calibration from camera info, 441 ground-truth poses of 21 "
                                    "topics, 21 frames with all, 0 outside a span) to " +
                                    back));
  const auto show = lt::runLinework("dataset show --decode " + back);
  ASSERT_EQ(show.status, 0) << show.output;
  EXPECT_THAT(show.output, HasSubstr("ground truth: 441 poses, 0 points"));
  // Every pose name at every frame (the values: rosbag_test and the figures below).
  const ld::Dataset round_trip = ld::Dataset::open(back);
  ASSERT_EQ(round_trip.size(), sample.size());
  for (const ld::PoseSample& s : sample.groundTruthPoses()) {
    EXPECT_TRUE(round_trip.groundTruthPose(s.frame, s.name)) << s.name << " at " << s.frame;
  }

  // Replay and eval of both, as README.md runs them (Find needs ground-truth points,
  // which the import does not read: the pose tracker alone).
  std::map<std::string, std::string> summary;
  std::map<std::string, nlohmann::json> report;
  std::map<std::string, ld::Estimates> estimates;
  for (const auto& [key, ds] : {std::pair{"sample", kSample}, std::pair{"bag", back}}) {
    const std::string run = (dir / ("run_" + std::string(key))).string();
    const std::string out = (dir / ("eval_" + std::string(key))).string();
    const auto r = lt::runLinework("replay " + ds + " --object CrossArm --rate max --out " + run);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("  tracked 21 of 21 frames\n")) << key;
    const auto e =
        lt::runLinework("eval " + ds + " --estimates " + run + " --out " + out + " --no-plots");
    ASSERT_EQ(e.status, 0) << e.output;
    summary[key] = lineStarting(e.output, "poses of CrossArm");
    report[key] = nlohmann::json::parse(lt::readText(std::filesystem::path(out) / "report.json"));
    estimates[key] = ld::readEstimates(run);
  }
  EXPECT_THAT(summary["sample"], HasSubstr("21 of 21 frames ok"));
  EXPECT_EQ(summary["bag"], summary["sample"]);

  const nlohmann::json& a = report["sample"]["poses"];
  const nlohmann::json& b = report["bag"]["poses"];
  EXPECT_EQ(b["object"], a["object"]);
  EXPECT_EQ(b["ok"], a["ok"]);
  for (const char* stats : {"translation_mm", "rotation_deg"}) {
    for (const char* f : {"mean", "median", "rmse", "max"}) {
      EXPECT_NEAR(b[stats][f].get<double>(), a[stats][f].get<double>(), 1e-9) << stats << f;
    }
  }
  for (const char* f : {"translation_mm_per_frame", "rotation_deg_per_frame"}) {
    EXPECT_NEAR(b["drift"][f].get<double>(), a["drift"][f].get<double>(), 1e-9) << f;
  }
  // The tracker's poses themselves: same images and calibration, a start 1 ulp away.
  // 1e-12 m is 1000 ulp at 2 m; a tracker step that saw other pixels moves them >= 1e-6 m.
  const auto& pa = estimates["sample"].poses;
  const auto& pb = estimates["bag"].poses;
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pb[i].status, pa[i].status) << "frame " << pa[i].frame;
    EXPECT_LT((pb[i].T_ref_obj.matrix() - pa[i].T_ref_obj.matrix()).cwiseAbs().maxCoeff(), 1e-12)
        << "frame " << pa[i].frame;
  }
}

TEST(RosbagCli, GroundTruthTopicsAndNamesMustPair) {
  const std::filesystem::path dir = lt::testTempDir();
  const std::string bag = (dir / "sweep.bag").string();
  ASSERT_EQ(lt::runLinework("dataset export --format rosbag " + kSample + " --out " + bag).status,
            0);
  const std::string base = "dataset import --format rosbag " + bag + kTopics;
  const std::string out = " --out " + (dir / "ds").string();
  const std::string mismatch =
      "linework: give one --gt-frame NAME per --gt-topic TOPIC, in the same order (got ";
  const std::string tail =
      " --gt-frame; a single --gt-topic without --gt-frame is named stereo_left)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --gt-topic /linework/groundtruth/CrossArm --gt-topic /linework/groundtruth/Pole "
       "--gt-frame CrossArm",
       mismatch + "2 --gt-topic and 1" + tail},
      {" --gt-frame CrossArm", mismatch + "0 --gt-topic and 1" + tail},
      {" --gt-topic /linework/groundtruth/CrossArm --gt-frame CrossArm --gt-topic "
       "/linework/groundtruth/Pole --gt-frame CrossArm",
       "linework: ground-truth name 'CrossArm' is given twice (--gt-frame): one name per "
       "--gt-topic"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = lt::runLinework(base + args + out);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_EQ(r.output, message + "\n") << args;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "ds"));

  // One --gt-topic without --gt-frame: its poses are stereo_left.
  const auto one = lt::runLinework(base + " --gt-topic /linework/groundtruth/stereo_left" + out);
  ASSERT_EQ(one.status, 0) << one.output;
  const ld::Dataset ds = ld::Dataset::open((dir / "ds").string());
  EXPECT_EQ(ds.groundTruthPoses().size(), 21u);
  EXPECT_TRUE(ds.groundTruthPose(20, "stereo_left"));
}
