// Which kind of DB a YAML file holds, so a tool can take either.
#pragma once

#include <string>

namespace linework::models {

enum class DbKind { kRobot, kEnvironment };

/// Looks at the top-level keys of `path`: `format: linework-environment-db` or
/// `objects:` is an Environment DB, `arm:` a Robot DB. Throws ParseError (file and
/// line) for unreadable files, YAML syntax errors, or a file that is neither.
DbKind detectDbKind(const std::string& path);

}  // namespace linework::models
