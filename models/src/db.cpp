#include <linework/models/db.hpp>

#include "yaml_io.hpp"

namespace linework::models {

DbKind detectDbKind(const std::string& path) {
  const yaml::Document doc = yaml::load(path);
  if (!doc.root.IsMap()) {
    yaml::fail(doc, doc.root, "expected a Robot DB or an Environment DB (a YAML map)");
  }
  const YAML::Node format = doc.root["format"];
  if ((format && format.IsScalar() && format.Scalar() == "linework-environment-db") ||
      doc.root["objects"]) {
    return DbKind::kEnvironment;
  }
  if (doc.root["arm"]) return DbKind::kRobot;
  yaml::fail(doc, doc.root,
             "neither a Robot DB (no 'arm:' key) nor an Environment DB (no 'objects:' key)");
}

}  // namespace linework::models
