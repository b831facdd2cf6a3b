// Model-based frame overlay tracking (vision/tracker.hpp) on a simulated stereo
// sequence of the default scene: the robot's default sweep (sim::namedSweep("default"))
// rendered with image noise, the crossarm tracked with its Environment DB .cao model.
//
// Ground truth: T_cam_obj = inverse(T_world_left) * T_world_CrossArm from the dataset's
// ground-truth poses (the simulated left camera and the crossarm).
//
// Tolerances are the acceptance figures (mean translation <= 1 mm, max <= 3 mm,
// mean geodesic rotation <= 0.3 deg). They are reachable because, at the ~1.4 m range of
// the crossarm with f = 554 px, 1 mm across the view is 0.4 px, and moving edges locate an
// intensity step to ~0.1 px under 1 grey level of noise; depth (along the view) is what
// mono resolves worst (a 1.8 m long bar gives its scale only through its end and the
// insulator), which the 0.3 m stereo baseline fixes: hence stereo beats mono.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>

#include <linework/calibration/calibration_file.hpp>
#include <linework/datasets/dataset.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/pose.hpp>
#include <linework/models/robot.hpp>
#include <linework/sim/synth.hpp>
#include <linework/vision/overlay.hpp>
#include <linework/vision/tracker.hpp>
#include <linework/vision/tracker_model.hpp>

#include "support/property.hpp"

namespace lw = linework;
using ::testing::HasSubstr;

namespace {

const std::string kSource = LINEWORK_SOURCE_DIR;

struct Errors {
  double mean_mm = 0, max_mm = 0, mean_deg = 0, max_deg = 0;
  int ok = 0, frames = 0;
};

// The simulated sequence, made once for the suite.
class Sequence {
 public:
  static Sequence& get() {
    static Sequence s;
    return s;
  }
  ~Sequence() { std::filesystem::remove(model_file); }
  std::optional<lw::models::StereoRig> rig_;
  const lw::models::StereoRig& rig() const { return *rig_; }
  std::vector<lw::models::StereoFrame> frames;
  std::vector<Eigen::Isometry3d> truth;  // T_left_crossarm per frame
  std::string model_file;                // crossarm + insulators, crossarm frame

 private:
  Sequence() {
    const auto robot = lw::models::loadRobot(kSource + "/models/robots/lw6_boom/robot.yaml");
    const auto scene =
        lw::models::Environment::load(kSource + "/models/scenes/pole_crossarm/environment.yaml");
    rig_ = lw::calibration::readStereoCalibration(robot.stereo->calibration_path).rig;
    const auto dir = std::filesystem::temp_directory_path() /
                     ("linework_tracker_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    lw::sim::SynthOptions options;
    options.frame_rate_hz = 6.0;  // 4 s sweep -> 25 frames
    options.image_noise_sigma_dn = 1.0;
    options.seed = 7;
    options.overwrite = true;
    lw::sim::synthesizeDataset(robot, scene, *rig_, lw::sim::namedSweep("default", robot),
                               dir.string(), options);
    const auto dataset = lw::datasets::Dataset::open(dir.string());
    for (std::int64_t k = 0; k < dataset.size(); ++k) {
      frames.push_back(dataset.loadFrame(k));
      const auto T_world_left = dataset.groundTruthPose(k, "stereo_left");
      const auto T_world_obj = dataset.groundTruthPose(k, "CrossArm");
      truth.push_back(T_world_left->inverse() * *T_world_obj);
    }
    std::filesystem::remove_all(dir);
    model_file = (std::filesystem::temp_directory_path() /
                  ("linework_tracker_test_crossarm_" + std::to_string(::getpid()) + ".cao"))
                     .string();
    lw::models::writeCao(model_file, lw::vision::assemblyTrackerModel(scene, "CrossArm"));
  }
};

Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T, double t_m, double r_deg,
                            std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d dt(n(rng), n(rng), n(rng));
  const Eigen::Vector3d dr(n(rng), n(rng), n(rng));
  Eigen::Isometry3d D =
      lw::models::fromRotationVector(dt.normalized() * t_m, dr.normalized() * r_deg * M_PI / 180.0);
  return D * T;
}

void accumulate(Errors& e, const lw::vision::TrackedPose& pose, const Eigen::Isometry3d& truth) {
  ++e.frames;
  if (pose.status != lw::vision::TrackStatus::kOk) return;
  ++e.ok;
  const double t_mm = (pose.T_frame_obj.translation() - truth.translation()).norm() * 1e3;
  const double r_deg =
      lw::models::rotationDistance(pose.T_frame_obj.linear(), truth.linear()) * 180.0 / M_PI;
  e.mean_mm += t_mm;
  e.mean_deg += r_deg;
  e.max_mm = std::max(e.max_mm, t_mm);
  e.max_deg = std::max(e.max_deg, r_deg);
}

void finish(Errors& e) {
  if (e.ok > 0) {
    e.mean_mm /= e.ok;
    e.mean_deg /= e.ok;
  }
}

std::string describe(const Errors& e) {
  return std::to_string(e.ok) + "/" + std::to_string(e.frames) + " ok, translation mean " +
         std::to_string(e.mean_mm) + " mm max " + std::to_string(e.max_mm) + " mm, rotation mean " +
         std::to_string(e.mean_deg) + " deg max " + std::to_string(e.max_deg) + " deg";
}

// Tracks the whole sequence from a prior 2 mm / 0.3 deg off the first frame's truth (an
// Environment DB + kinematics prior of that quality).
Errors runUncached(bool stereo, unsigned features);
Errors run(bool stereo, unsigned features) {
  static std::map<std::pair<bool, unsigned>, Errors> cache;
  const auto key = std::make_pair(stereo, features);
  if (!cache.count(key)) cache[key] = runUncached(stereo, features);
  return cache[key];
}
Errors runUncached(bool stereo, unsigned features) {
  Sequence& seq = Sequence::get();
  lw::vision::TrackerOptions options;
  options.features = features;
  auto rng = lw::testing::rng();
  const Eigen::Isometry3d prior = perturbed(seq.truth[0], 0.002, 0.3, rng);
  Errors e;
  if (stereo) {
    lw::vision::ModelTracker tracker(seq.rig(), Sequence::get().model_file, options);
    accumulate(e, tracker.initFromPose(seq.frames[0], prior), seq.truth[0]);
    for (std::size_t k = 1; k < seq.frames.size(); ++k) {
      accumulate(e, tracker.track(seq.frames[k]), seq.truth[k]);
    }
  } else {
    lw::vision::ModelTracker tracker(seq.rig().left, Sequence::get().model_file, options);
    accumulate(e, tracker.initFromPose(seq.frames[0].left, prior), seq.truth[0]);
    for (std::size_t k = 1; k < seq.frames.size(); ++k) {
      accumulate(e, tracker.track(seq.frames[k].left), seq.truth[k]);
    }
  }
  finish(e);
  return e;
}

}  // namespace

TEST(ModelTracker, StereoSequenceMeetsTheAccuracyGoal) {
  const Errors e = run(true, lw::vision::kEdgeFeature | lw::vision::kKltFeature);
  SCOPED_TRACE("stereo edge+klt: " + describe(e) + lw::testing::replay());
  std::printf("stereo edge+klt: %s\n", describe(e).c_str());
  EXPECT_EQ(e.ok, e.frames);
  EXPECT_LE(e.mean_mm, 1.0);
  EXPECT_LE(e.max_mm, 3.0);
  EXPECT_LE(e.mean_deg, 0.3);
}

TEST(ModelTracker, StereoBeatsMonoOnTheSameFrames) {
  const unsigned features = lw::vision::kEdgeFeature | lw::vision::kKltFeature;
  const Errors stereo = run(true, features);
  const Errors mono = run(false, features);
  SCOPED_TRACE("stereo: " + describe(stereo) + "; mono: " + describe(mono));
  std::printf("stereo: %s\nmono:   %s\n", describe(stereo).c_str(), describe(mono).c_str());
  EXPECT_EQ(stereo.ok, stereo.frames);
  EXPECT_LT(stereo.mean_mm, mono.mean_mm);
}

TEST(ModelTracker, DetectsAnOcclusionAndRecoversFromThePrior) {
  Sequence& seq = Sequence::get();
  lw::vision::ModelTracker tracker(seq.rig(), Sequence::get().model_file);
  auto rng = lw::testing::rng();
  std::size_t frame = 0;
  // The prior: the truth of the present frame, 2 mm / 0.3 deg off (what the Environment
  // DB and the arm's kinematics give).
  tracker.setPosePrior([&](const lw::models::Image&, const std::optional<Eigen::Isometry3d>&) {
    return std::optional<Eigen::Isometry3d>(perturbed(seq.truth[frame], 0.002, 0.3, rng));
  });
  ASSERT_EQ(tracker.initFromPose(seq.frames[0], seq.truth[0]).status, lw::vision::TrackStatus::kOk);
  int lost = 0;
  Errors after;
  for (frame = 1; frame < 17; ++frame) {
    lw::models::StereoFrame f = seq.frames[frame];
    const bool occluded = frame >= 8 && frame < 11;
    if (occluded) {  // something passes in front of both cameras: a flat gray image
      std::fill(f.left.data.begin(), f.left.data.end(), 90);
      std::fill(f.right.data.begin(), f.right.data.end(), 90);
    }
    const auto pose = tracker.track(f);
    if (occluded) {
      EXPECT_EQ(pose.status, lw::vision::TrackStatus::kLost) << "frame " << frame;
      lost += pose.status == lw::vision::TrackStatus::kLost;
    } else if (frame >= 11) {
      accumulate(after, pose, seq.truth[frame]);
      if (frame == 11) EXPECT_TRUE(tracker.diagnostics().reinitialised);
    }
  }
  finish(after);
  SCOPED_TRACE("after the occlusion: " + describe(after));
  EXPECT_EQ(lost, 3);
  EXPECT_EQ(after.ok, after.frames);
  EXPECT_LE(after.mean_mm, 1.0);
}

TEST(ModelTracker, DetectsAJumpAndRecoversFromThePrior) {
  Sequence& seq = Sequence::get();
  lw::vision::ModelTracker tracker(seq.rig(), Sequence::get().model_file);
  auto rng = lw::testing::rng();
  std::size_t frame = 0;
  tracker.setPosePrior([&](const lw::models::Image&, const std::optional<Eigen::Isometry3d>&) {
    return std::optional<Eigen::Isometry3d>(perturbed(seq.truth[frame], 0.002, 0.3, rng));
  });
  ASSERT_EQ(tracker.initFromPose(seq.frames[0], seq.truth[0]).status, lw::vision::TrackStatus::kOk);
  // The camera jumps: frame 1 is followed by frame 1 shifted by 40 px (the image moves
  // while the tracker expects a small motion), then the sequence goes on.
  Errors after;
  bool detected = false;
  for (frame = 1; frame < 15; ++frame) {
    lw::models::StereoFrame f = seq.frames[frame];
    if (frame == 6) {
      // Shift both images 40 px left: a sudden jump of the view.
      for (auto* image : {&f.left, &f.right}) {
        const int w = image->width, c = image->channels;
        for (int v = 0; v < image->height; ++v) {
          auto* row = &image->data[static_cast<std::size_t>(v) * w * c];
          std::copy(row + 40 * c, row + w * c, row);
        }
      }
    }
    const auto pose = tracker.track(f);
    if (frame == 6) {
      // Either the jump is seen as a loss, or the pose follows the jump (then it is far
      // from the truth of the unshifted frame, and a re-initialisation must follow).
      detected =
          pose.status == lw::vision::TrackStatus::kLost || tracker.diagnostics().reinitialised;
    } else if (frame >= 8) {
      accumulate(after, pose, seq.truth[frame]);
    }
  }
  finish(after);
  SCOPED_TRACE("after the jump: " + describe(after));
  EXPECT_TRUE(detected);
  EXPECT_EQ(after.ok, after.frames);
  EXPECT_LE(after.mean_mm, 1.0);
}

TEST(ModelTracker, CovarianceIsFiniteAndPositive) {
  Sequence& seq = Sequence::get();
  lw::vision::ModelTracker tracker(seq.rig(), Sequence::get().model_file);
  tracker.initFromPose(seq.frames[0], seq.truth[0]);
  const auto pose = tracker.track(seq.frames[1]);
  ASSERT_EQ(pose.status, lw::vision::TrackStatus::kOk);
  ASSERT_TRUE(pose.covariance.allFinite());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(pose.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // The translation standard deviation is far below a millimetre for ~hundreds of edge
  // sites at 0.1-0.3 px each: sigma_t ~ z sigma_px / (f sqrt(n)) ~ 1e-4 m.
  EXPECT_LT(std::sqrt(pose.covariance.topLeftCorner<3, 3>().trace()), 0.003);
  EXPECT_TRUE(std::isfinite(pose.residual_px));
  EXPECT_GT(tracker.diagnostics().edge_features, 20);
}

// A model split into files as ViSP users write them: main.cao loads parts/faces.cao,
// which loads round/round.cao (the insulators' cylinders and circles) with a pose
// t=[...], tu=[...]; the part's points are stored in the part's frame. ViSP loads
// main.cao itself (vpMbTracker::loadCAOModel), Linework's refinement reads it with
// models::readCao. Tracked from the same prior, the poses must equal those of the same
// model flattened into one file: the arithmetic is the same up to the rounding of the
// part's points through the include's pose (~1e-16 m), far below the 1e-9 m bound.
TEST(ModelTracker, IncludedModelTracksLikeTheFlattenedModel) {
  Sequence& seq = Sequence::get();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("linework_tracker_includes_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "parts" / "round");
  const lw::models::CaoModel whole = lw::models::readCao(seq.model_file);
  ASSERT_FALSE(whole.cylinders.empty());
  ASSERT_FALSE(whole.circles.empty());
  Eigen::Isometry3d T_faces_round = Eigen::Isometry3d::Identity();
  T_faces_round.translation() = Eigen::Vector3d(0.25, -0.5, 0.125);
  T_faces_round.linear() =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d tu = Eigen::AngleAxisd(T_faces_round.linear()).angle() *
                             Eigen::AngleAxisd(T_faces_round.linear()).axis();
  lw::models::CaoModel round = whole, faces = whole;
  round.lines.clear();
  round.faces_from_lines.clear();
  round.faces_from_points.clear();
  for (auto& p : round.points_m) p = T_faces_round.inverse() * p;
  faces.cylinders.clear();
  faces.circles.clear();
  lw::models::writeCao((dir / "parts" / "round" / "round.cao").string(), round);
  char load[256];
  std::snprintf(load, sizeof(load),
                "load(\"round/round.cao\", t=[%.17g; %.17g; %.17g], "
                "tu=[%.17g; %.17g; %.17g])\n",
                T_faces_round.translation().x(), T_faces_round.translation().y(),
                T_faces_round.translation().z(), tu.x(), tu.y(), tu.z());
  std::ofstream((dir / "parts" / "faces.cao").string())
      << "V1\n"
      << load << lw::models::caoText(faces).substr(3);
  std::ofstream((dir / "main.cao").string()) << "V1\nload(\"parts/faces.cao\")\n0\n0\n0\n0\n";
  const std::string flat = (dir / "flat.cao").string();
  lw::models::writeCao(flat, lw::models::readCao((dir / "main.cao").string()));

  lw::vision::TrackerOptions options;
  options.features = lw::vision::kEdgeFeature;
  auto rng = lw::testing::rng();
  const Eigen::Isometry3d prior = perturbed(seq.truth[0], 0.002, 0.3, rng);
  lw::vision::ModelTracker included(seq.rig(), (dir / "main.cao").string(), options);
  lw::vision::ModelTracker flattened(seq.rig(), flat, options);
  const int frames = std::min<int>(6, static_cast<int>(seq.frames.size()));
  for (int k = 0; k < frames; ++k) {
    const auto a =
        k == 0 ? included.initFromPose(seq.frames[0], prior) : included.track(seq.frames[k]);
    const auto b =
        k == 0 ? flattened.initFromPose(seq.frames[0], prior) : flattened.track(seq.frames[k]);
    ASSERT_EQ(a.status, lw::vision::TrackStatus::kOk) << k;
    ASSERT_EQ(b.status, lw::vision::TrackStatus::kOk) << k;
    EXPECT_LE((a.T_frame_obj.translation() - b.T_frame_obj.translation()).norm(), 1e-9) << k;
    EXPECT_LE(lw::models::rotationDistance(a.T_frame_obj.linear(), b.T_frame_obj.linear()), 1e-9)
        << k;
    // And the model is the crossarm: within the sequence's accuracy goal of the truth.
    EXPECT_LE((a.T_frame_obj.translation() - seq.truth[k].translation()).norm(), 3e-3) << k;
  }
  std::filesystem::remove_all(dir);
}

TEST(ModelTracker, RefusesBadInputWithAClearMessage) {
  Sequence& seq = Sequence::get();
  // A model file that does not parse.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("linework_tracker_bad_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto bad = (dir / "bad.cao").string();
  std::ofstream(bad) << "V1\n# points\n2\n0 0 0\nnot a point\n";
  try {
    lw::vision::ModelTracker tracker(seq.rig(), bad);
    ADD_FAILURE() << "a bad model was accepted";
  } catch (const lw::models::ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.cao:5"));
  }
  try {
    lw::vision::ModelTracker tracker(seq.rig(), (dir / "missing.cao").string());
    ADD_FAILURE() << "a missing model was accepted";
  } catch (const lw::models::ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.cao"));
  }
  std::filesystem::remove_all(dir);

  // Invalid options.
  lw::vision::TrackerOptions options;
  options.features = lw::vision::kDepthFeature;
  try {
    lw::vision::ModelTracker tracker(seq.rig().left, Sequence::get().model_file, options);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("features must include edge or klt"));
  }
  EXPECT_THROW(lw::vision::parseTrackerFeatures("edge,sift"), std::invalid_argument);
  EXPECT_EQ(lw::vision::parseTrackerFeatures("edge,klt"),
            lw::vision::kEdgeFeature | lw::vision::kKltFeature);

  // A pose that is not rigid, an image of the wrong size, a missing right image.
  lw::vision::ModelTracker tracker(seq.rig(), Sequence::get().model_file);
  Eigen::Isometry3d scaled = seq.truth[0];
  scaled.linear() *= 1.1;
  const auto p1 = tracker.initFromPose(seq.frames[0], scaled);
  EXPECT_EQ(p1.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_THAT(tracker.diagnostics().message, HasSubstr("not a rigid transform"));
  lw::models::StereoFrame small = seq.frames[0];
  small.left.width = 320;
  const auto p2 = tracker.track(small);
  EXPECT_EQ(p2.status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_THAT(tracker.diagnostics().message, HasSubstr("left image is 320 x 480"));
  lw::models::StereoFrame no_right = seq.frames[0];
  no_right.right = {};
  EXPECT_EQ(tracker.track(no_right).status, lw::vision::TrackStatus::kInvalidInput);
  EXPECT_THAT(tracker.diagnostics().message, HasSubstr("needs the right image"));
  // Not initialised and no prior.
  EXPECT_EQ(tracker.track(seq.frames[0]).status, lw::vision::TrackStatus::kNotInitialised);
}

TEST(Overlay, DrawsTheFrontFacesOfABoxAtItsProjection) {
  // A 0.2 m cube 1 m in front of a distortion-free camera, seen face-on: the front face's
  // four corners project to (cx +- f 0.1 / 0.9, cy +- f 0.1 / 0.9); the back face is
  // hidden (culled) and its corners, at depth 1.1 m, project inside the front face.
  const lw::models::PinholeCamera camera(640, 480, 500, 500, 319.5, 239.5);
  const auto cube = lw::models::caoBox(Eigen::Vector3d(0.2, 0.2, 0.2));
  lw::models::Image image{640, 480, 1, std::vector<std::uint8_t>(640 * 480, 0), 0.0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1.0);
  const int pieces = lw::vision::drawWireframe(image, camera, cube, T);
  EXPECT_GT(pieces, 0);
  ASSERT_EQ(image.channels, 3);
  const auto green = [&](double u, double v) {
    const auto* p = &image.data[(static_cast<std::size_t>(std::lround(v)) * 640 +
                                 static_cast<std::size_t>(std::lround(u))) *
                                3];
    return p[0] == 0 && p[1] == 255 && p[2] == 0;
  };
  const double d = 500 * 0.1 / 0.9;
  EXPECT_TRUE(green(319.5 - d, 239.5));  // left edge of the front face
  EXPECT_TRUE(green(319.5 + d, 239.5));
  EXPECT_TRUE(green(319.5, 239.5 - d));
  const double back = 500 * 0.1 / 1.1;
  EXPECT_FALSE(green(319.5 - back, 239.5));  // the back face's edge is culled
  EXPECT_FALSE(green(319.5, 239.5));
  // Without culling the back face shows.
  lw::models::Image all{640, 480, 1, std::vector<std::uint8_t>(640 * 480, 0), 0.0};
  lw::vision::OverlayOptions options;
  options.cull_back_faces = false;
  lw::vision::drawWireframe(all, camera, cube, T, options);
  const auto* p = &all.data[(240 * 640 + static_cast<int>(std::lround(319.5 - back))) * 3];
  EXPECT_EQ(p[1], 255);
}
