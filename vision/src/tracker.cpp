// Model-based tracking: options, feature names and the model check (see tracker.hpp).
// The ViSP part is tracker_visp.cpp (compiled as C++17).
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>
#include <linework/vision/tracker.hpp>

#include "tracker_internal.hpp"

namespace linework::vision {

namespace detail {

ModelGeometry readTrackerModel(const std::string& path) {
  const models::CaoModel cao = models::readCao(path);
  if (cao.faces_from_points.empty() && cao.faces_from_lines.empty() && cao.lines.empty() &&
      cao.cylinders.empty() && cao.circles.empty()) {
    throw models::ParseError({path, 0, 0}, "the model has nothing to track");
  }
  ModelGeometry g;
  g.points = cao.points_m;
  for (const auto& f : cao.faces_from_points) g.faces.push_back({f.indices});
  std::vector<bool> used(cao.lines.size(), false);
  for (const auto& f : cao.faces_from_lines) {
    ModelGeometry::Polygon poly;
    for (int l : f.indices) {
      used[l] = true;
      poly.points.push_back(cao.lines[l].a);
    }
    g.faces.push_back(poly);
  }
  for (std::size_t l = 0; l < cao.lines.size(); ++l) {
    if (!used[l]) g.free_lines.emplace_back(cao.lines[l].a, cao.lines[l].b);
  }
  for (const auto& c : cao.circles)
    g.circles.push_back({c.centre, c.plane_a, c.plane_b, c.radius_m});
  for (const auto& c : cao.cylinders) g.cylinders.push_back({c.axis_a, c.axis_b, c.radius_m});
  return g;
}

}  // namespace detail

unsigned parseTrackerFeatures(std::string_view text) {
  unsigned features = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string_view word = text.substr(start, end - start);
    if (word == "edge") {
      features |= kEdgeFeature;
    } else if (word == "klt") {
      features |= kKltFeature;
    } else if (word == "depth") {
      features |= kDepthFeature;
    } else {
      throw std::invalid_argument("features: unknown feature '" + std::string(word) + "' in '" +
                                  std::string(text) + "' (expected edge, klt, depth)");
    }
    start = end + 1;
  }
  return features;
}

std::string trackerFeaturesName(unsigned features) {
  std::string name;
  for (auto [bit, word] : {std::pair{kEdgeFeature, "edge"}, std::pair{kKltFeature, "klt"},
                           std::pair{kDepthFeature, "depth"}}) {
    if (features & bit) name += (name.empty() ? "" : "+") + std::string(word);
  }
  return name.empty() ? "none" : name;
}

bool TrackerOptions::isValid(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = "TrackerOptions: " + text;
    return false;
  };
  if ((features & ~7u) != 0 || (features & (kEdgeFeature | kKltFeature)) == 0) {
    return fail("features must include edge or klt (depth alone is not supported), got " +
                trackerFeaturesName(features));
  }
  if (!config_xml.empty() && !std::filesystem::is_regular_file(config_xml)) {
    return fail("config_xml '" + config_xml + "' does not exist");
  }
  if (me.mask_size < 3 || me.mask_size % 2 == 0) return fail("me.mask_size must be odd and >= 3");
  if (me.mask_number < 1) return fail("me.mask_number must be >= 1");
  if (me.range_px < 1 || me.range_px > 100) return fail("me.range_px must be in [1, 100]");
  if (!(me.threshold > 0)) return fail("me.threshold must be > 0");
  if (!(me.mu1 >= 0 && me.mu1 <= 1) || !(me.mu2 >= 0 && me.mu2 <= 1))
    return fail("me.mu1 and me.mu2 must be in [0, 1]");
  if (!(me.sample_step_px >= 1)) return fail("me.sample_step_px must be >= 1");
  if (klt.max_features < 1) return fail("klt.max_features must be >= 1");
  if (klt.window_size_px < 3) return fail("klt.window_size_px must be >= 3");
  if (!(klt.quality > 0 && klt.quality < 1)) return fail("klt.quality must be in (0, 1)");
  if (!(klt.min_distance_px > 0)) return fail("klt.min_distance_px must be > 0");
  if (klt.block_size < 1 || klt.pyramid_levels < 0 || klt.mask_border_px < 0)
    return fail("klt.block_size >= 1, pyramid_levels >= 0, mask_border_px >= 0");
  if (!(angle_appear_deg > 0 && angle_appear_deg < angle_disappear_deg && angle_disappear_deg < 90))
    return fail("need 0 < angle_appear_deg < angle_disappear_deg < 90");
  if (!(near_clipping_m > 0 && near_clipping_m < far_clipping_m && std::isfinite(far_clipping_m)))
    return fail("need 0 < near_clipping_m < far_clipping_m (finite)");
  if (depth_sampling_step_px < 1) return fail("depth_sampling_step_px must be >= 1");
  if (!(lambda > 0 && lambda <= 2)) return fail("lambda must be in (0, 2]");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (init_refine_iterations < 0) return fail("init_refine_iterations must be >= 0");
  if (loss.min_edge_features < 0 || loss.min_klt_features < 0)
    return fail("loss.min_*_features must be >= 0");
  if (!(loss.min_edge_support >= 0 && loss.min_edge_support <= 1))
    return fail("loss.min_edge_support must be in [0, 1]");
  if (!(loss.max_projection_error_deg > 0) || !(loss.max_residual_px > 0) ||
      !(loss.max_translation_jump_m > 0) || !(loss.max_rotation_jump_deg > 0))
    return fail("loss thresholds must be > 0");
  return true;
}

}  // namespace linework::vision
