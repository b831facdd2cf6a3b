// Tracker models of assemblies (see tracker_model.hpp).
#include <functional>
#include <stdexcept>

#include <linework/vision/tracker_model.hpp>

namespace linework::vision {

void appendCao(models::CaoModel& root, const models::CaoModel& part,
               const Eigen::Isometry3d& T_root_part, const std::string& prefix) {
  const int p0 = static_cast<int>(root.points_m.size());
  const int l0 = static_cast<int>(root.lines.size());
  const auto named = [&](const std::string& name) {
    return name.empty() || prefix.empty() ? name : prefix + name;
  };
  for (const auto& p : part.points_m) root.points_m.push_back(T_root_part * p);
  for (auto line : part.lines) {
    line.a += p0;
    line.b += p0;
    line.name = named(line.name);
    root.lines.push_back(line);
  }
  for (auto face : part.faces_from_lines) {
    for (int& i : face.indices) i += l0;
    face.name = named(face.name);
    root.faces_from_lines.push_back(face);
  }
  for (auto face : part.faces_from_points) {
    for (int& i : face.indices) i += p0;
    face.name = named(face.name);
    root.faces_from_points.push_back(face);
  }
  for (auto c : part.cylinders) {
    c.axis_a += p0;
    c.axis_b += p0;
    c.name = named(c.name);
    root.cylinders.push_back(c);
  }
  for (auto c : part.circles) {
    c.centre += p0;
    c.plane_a += p0;
    c.plane_b += p0;
    c.name = named(c.name);
    root.circles.push_back(c);
  }
}

models::CaoModel assemblyTrackerModel(const models::Environment& environment,
                                      const std::string& object, int depth) {
  const models::Object* root = environment.findObject(object);
  if (!root) throw std::out_of_range("assemblyTrackerModel: no object '" + object + "'");
  models::CaoModel model;
  model.name = object + " assembly";
  const std::function<void(const models::Object&, int)> add = [&](const models::Object& o,
                                                                  int level) {
    const bool has_model =
        !o.tracker_model.empty() || o.shape.kind != models::ObjectShape::Kind::None;
    if (has_model) {
      appendCao(model, environment.trackerModel(o), environment.relativePose(object, o.name),
                level == 0 ? "" : o.name + "/");
    }
    if (depth >= 0 && level >= depth) return;
    for (const auto& child : environment.objects()) {
      if (child.parent == o.name) add(child, level + 1);
    }
  };
  add(*root, 0);
  return model;
}

}  // namespace linework::vision
