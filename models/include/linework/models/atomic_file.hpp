// Writing a file so that a reader sees the old file or the new one, never a part: the
// one helper of the libraries for it (reports, page files).
#pragma once

#include <string>
#include <string_view>

namespace linework::models {

/// Writes `bytes` to a temporary file beside `path` (".NAME.tmp<pid>", same folder, so
/// the rename stays on one file system) and renames it over `path`. The folder must
/// exist. Throws std::runtime_error "cannot write 'PATH'" or "cannot write 'PATH': <why>"
/// when either step fails; the temporary file is removed then and `path` is unchanged.
void writeFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace linework::models
