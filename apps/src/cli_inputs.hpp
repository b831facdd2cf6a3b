// Command-line inputs and outputs shared by the subcommands: file globs, output paths,
// pinhole intrinsics, atomic file writes. Bad input throws std::invalid_argument naming
// the option (exit status 2).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace linework::apps {

/// The files (not folders) that a shell glob matches, sorted. Throws when none match
/// ("--images 'x/*.png' matches no file (quote the pattern ...)").
std::vector<std::string> expandGlob(const std::string& pattern, const std::string& option);
/// Writes `text` to a temporary file beside `path` and renames it over `path`, so readers
/// see the old file or the new one, never a part. Throws std::runtime_error
/// "cannot write 'PATH'[: why]" (the temporary file removed) when either step fails.
/// (models::writeFileAtomically, models/atomic_file.hpp.)
void writeFileAtomically(const std::string& path, const std::string& text);
/// "fx,fy,cx,cy" in pixels, each finite and fx, fy > 0.
std::array<double, 4> parseIntrinsics(const std::string& text, const std::string& option);

}  // namespace linework::apps
