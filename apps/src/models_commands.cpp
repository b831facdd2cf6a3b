#include <iostream>

#include <linework/models/db.hpp>
#include <linework/models/environment.hpp>
#include <linework/models/mesh.hpp>
#include <linework/models/robot.hpp>

#include "commands.hpp"

namespace linework::apps {

int modelsShow(const std::string& file) {
  switch (models::detectDbKind(file)) {
    case models::DbKind::kRobot:
      std::cout << models::describe(models::loadRobot(file));
      break;
    case models::DbKind::kEnvironment:
      std::cout << models::describe(models::Environment::load(file));
      break;
  }
  return 0;
}

int modelsImport(const ImportArgs& args) {
  models::CadImportOptions options;
  options.mesh.unit_scale = args.unit_scale;
  options.mesh.merge = args.merge;
  options.overwrite = args.overwrite;
  const models::ImportSummary summary = models::importCad(args.input, args.out_dir, options);
  for (const auto& m : summary.meshes) {
    std::cout << "  " << m.name << ": " << m.vertices << " vertices, " << m.triangles
              << " triangles, " << m.cao_faces << " .cao faces -> " << m.obj_file << ", "
              << m.stl_file << ", " << m.cao_file << "\n";
  }
  std::cout << summary.message << "\n"
            << "Environment DB objects to paste under 'objects:': " << summary.environment_yaml_file
            << "\n";
  return 0;
}

}  // namespace linework::apps
