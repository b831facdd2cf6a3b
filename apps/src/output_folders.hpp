// Output files whose folders may not exist yet: `linework calibrate ... --out a/b/x.yaml`
// makes a/b. The check comes first (before any work, so bad input writes nothing), the
// folders are made right before the file is written. And results already there are kept
// unless --overwrite says otherwise.
#pragma once

#include <string>
#include <vector>

namespace linework::apps {

/// Nothing for "" (the option was not given). Checks that `path` can be written once its
/// missing folders are made: its nearest existing ancestor folder must be a writable
/// folder. Throws std::invalid_argument
///   "OPTION 'PATH': 'ANCESTOR' is not a folder" or
///   "OPTION 'PATH': folder 'ANCESTOR' is not writable".
void checkCreatableOutputPath(const std::string& path, const std::string& option);

/// Makes the missing folders of `path`'s parent (nothing for "" or when they exist).
/// Throws std::runtime_error "cannot create folder 'FOLDER': WHY".
void createOutputFolders(const std::string& path);

/// The one rule of the commands for results already on disk: throws
/// std::invalid_argument "DIR: already holds WHAT (give --overwrite)" when any of `files`
/// exists in `dir` and `overwrite` is false; nothing otherwise. Called before any work.
void refuseToOverwrite(const std::string& dir, const std::vector<std::string>& files,
                       const std::string& what, bool overwrite);

}  // namespace linework::apps
