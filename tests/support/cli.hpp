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

#include <signal.h>
#include <spawn.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace linework::testing {

/// `linework <args>` (through the shell, output to `log_file`), sent `signal_number` once
/// its output holds `ready_text` and `after_s` more seconds have passed: a command that
/// installs its signal handlers before printing `ready_text` is then certain to have
/// them, however loaded the machine (a fixed delay is not). Waits up to 120 s for the
/// text; the status is -1 when the command did not exit normally.
inline CliResult runLineworkAndSignal(const std::string& args, int signal_number,
                                      const std::string& ready_text, double after_s,
                                      const std::string& log_file) {
  const std::string cmd =
      "exec " + std::string(LINEWORK_EXE) + " " + args + " > " + log_file + " 2>&1";
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = -1;
  CliResult r;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
    return r;
  }
  const auto read_log = [&] {
    std::ifstream in(log_file);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (read_log().find(ready_text) == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {  // exited before it was ready
      r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      r.output = read_log();
      return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(after_s));
  kill(pid, signal_number);
  int status = 0;
  waitpid(pid, &status, 0);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = read_log();
  return r;
}

}  // namespace linework::testing
