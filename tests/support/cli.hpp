// Runs the `linework` executable of the build (LINEWORK_EXE, set by the test's CMake
// target) as a user would, capturing what it prints.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace linework::testing {

struct CliResult {
  int status = -1;     ///< Exit status; -1 when it did not exit normally.
  std::string output;  ///< stdout and stderr together.
};

/// `linework <args>` through the shell (quote arguments with spaces yourself); `env`,
/// when given, is put before it (VAR=value ...) for that one run.
inline CliResult runLinework(const std::string& args, const std::string& env = "") {
  const std::string cmd =
      (env.empty() ? "" : env + " ") + std::string(LINEWORK_EXE) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace linework::testing
