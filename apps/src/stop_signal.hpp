// Ctrl-C (SIGINT) and SIGTERM as a stop request for the commands that run until stopped
// (`linework capture`, `linework track --cameras`): while a StopOnSignal exists, those
// signals set a flag instead of killing the process, so the command finishes its output
// (closes its dataset, writes its poses.csv). The previous handlers come back when it is
// destroyed. One at a time (the flag is process-wide).
#pragma once

namespace linework::apps {

class StopOnSignal {
 public:
  StopOnSignal();   ///< Clears the flag and installs the handlers.
  ~StopOnSignal();  ///< Restores the previous handlers.
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

  /// True once SIGINT or SIGTERM came since construction.
  bool requested() const;

 private:
  using Handler = void (*)(int);
  Handler previous_int_;
  Handler previous_term_;
};

}  // namespace linework::apps
