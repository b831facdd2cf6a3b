// Points per second of linework::vision::triangulateBatch (each method, with and without
// the covariance) against OpenCV's cv::undistortPoints + cv::triangulatePoints +
// cv::convertPointsFromHomogeneous on the same 10 000 raw pixel pairs (nominal lw6_boom
// rig: 640 x 480, f = 554.26 px, k1 = -0.05, k2 = 0.01, 0.3 m baseline; points 0.5-5 m,
// 0.3 px Gaussian pixel noise). Read "items_per_second" = points per second.
//
// OpenCV's inputs are packed into cv::Mat beforehand (not timed), which favours OpenCV.
// cv::undistortPoints stops after 5 fixed-point iterations by default (not converged to
// the ~1e-9 px that Linework's Newton undistortion reaches); the "_Iter20" variant asks
// for up to 20 iterations / 1e-12 for a closer comparison. Both OpenCV variants give the
// DLT's answer only (no optimal method, no covariance, no status per point).
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include <linework/vision/triangulation.hpp>

namespace lv = linework::vision;
namespace lm = linework::models;

namespace {

constexpr int kPoints = 10000;

struct Input {
  lm::StereoRig rig;
  std::vector<Eigen::Vector4d> pairs;
  cv::Mat left, right;  // kPoints x 1, CV_64FC2, raw pixels
  cv::Mat K1, D1, K2, D2, P1, P2;
};

const Input& input() {
  static const Input in = [] {
    lm::Distortion d;
    d.k1 = -0.05;
    d.k2 = 0.01;
    const double f = 554.2562584220407;
    const lm::PinholeCamera cam(640, 480, f, f, 319.5, 239.5, d);
    Input x{
        lm::StereoRig{cam, cam, Eigen::Isometry3d::Identity()}, {}, {}, {}, {}, {}, {}, {}, {}, {}};
    x.rig.T_left_right.translation() = Eigen::Vector3d(0.3, 0, 0);
    const Eigen::Isometry3d T_rl = x.rig.T_right_left();
    std::mt19937_64 rng(20261213);
    std::uniform_real_distribution<double> u(20, 619), v(20, 459), z(0.5, 5.0);
    std::normal_distribution<double> noise(0.0, 0.3);
    x.left.create(kPoints, 1, CV_64FC2);
    x.right.create(kPoints, 1, CV_64FC2);
    while (static_cast<int>(x.pairs.size()) < kPoints) {
      const auto un = cam.undistort(Eigen::Vector2d(u(rng), v(rng)));
      const Eigen::Vector3d p = z(rng) * Eigen::Vector3d(un.normalized.x(), un.normalized.y(), 1);
      const auto m1 = cam.project(p);
      const auto m2 = cam.project(T_rl * p);
      if (!m1 || !m2 || !cam.inImage(*m2)) continue;
      const int i = static_cast<int>(x.pairs.size());
      x.pairs.emplace_back(m1->x() + noise(rng), m1->y() + noise(rng), m2->x() + noise(rng),
                           m2->y() + noise(rng));
      x.left.at<cv::Vec2d>(i) = cv::Vec2d(x.pairs.back()(0), x.pairs.back()(1));
      x.right.at<cv::Vec2d>(i) = cv::Vec2d(x.pairs.back()(2), x.pairs.back()(3));
    }
    x.K1 = (cv::Mat_<double>(3, 3) << f, 0, 319.5, 0, f, 239.5, 0, 0, 1);
    x.K2 = x.K1.clone();
    x.D1 = (cv::Mat_<double>(1, 5) << d.k1, d.k2, 0, 0, 0);
    x.D2 = x.D1.clone();
    // Normalized-coordinate projections: P1 = [I | 0], P2 = [R | t] = T_right_left.
    x.P1 = cv::Mat::eye(3, 4, CV_64F);
    x.P2 = cv::Mat::zeros(3, 4, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) x.P2.at<double>(r, c) = T_rl.linear()(r, c);
      x.P2.at<double>(r, 3) = T_rl.translation()(r);
    }
    return x;
  }();
  return in;
}

void linework(benchmark::State& state, bool covariance) {
  const Input& in = input();
  lv::TriangulationOptions options;
  options.method = static_cast<lv::TriangulationMethod>(state.range(0));
  options.compute_covariance = covariance;
  std::vector<lv::TriangulatedPoint> out;
  for (auto _ : state) {
    lv::triangulateBatch(in.rig, in.pairs, options, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  int ok = 0;
  for (const auto& p : out) ok += p.ok();
  state.counters["ok"] = ok;
  state.SetLabel(std::string(lv::toString(options.method)));
  state.SetItemsProcessed(state.iterations() * kPoints);
}

void BM_LineworkBatch(benchmark::State& state) { linework(state, true); }
void BM_LineworkBatchNoCovariance(benchmark::State& state) { linework(state, false); }

void opencv(benchmark::State& state, const cv::TermCriteria* criteria) {
  const Input& in = input();
  cv::Mat n1, n2, X4, X3;
  for (auto _ : state) {
    if (criteria) {
      cv::undistortPoints(in.left, n1, in.K1, in.D1, cv::noArray(), cv::noArray(), *criteria);
      cv::undistortPoints(in.right, n2, in.K2, in.D2, cv::noArray(), cv::noArray(), *criteria);
    } else {
      cv::undistortPoints(in.left, n1, in.K1, in.D1);
      cv::undistortPoints(in.right, n2, in.K2, in.D2);
    }
    cv::triangulatePoints(in.P1, in.P2, n1.reshape(1, kPoints).t(), n2.reshape(1, kPoints).t(), X4);
    cv::convertPointsFromHomogeneous(X4.t(), X3);
    benchmark::DoNotOptimize(X3.data);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

void BM_OpenCVUndistortTriangulate(benchmark::State& state) { opencv(state, nullptr); }
void BM_OpenCVUndistortTriangulate_Iter20(benchmark::State& state) {
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 20, 1e-12);
  opencv(state, &criteria);
}

}  // namespace

BENCHMARK(BM_LineworkBatch)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LineworkBatchNoCovariance)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCVUndistortTriangulate)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCVUndistortTriangulate_Iter20)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
