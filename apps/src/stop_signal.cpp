// Signals as a stop request (stop_signal.hpp).
#include "stop_signal.hpp"

#include <atomic>
#include <csignal>

namespace linework::apps {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void onStopSignal(int) { g_stop.store(true); }

}  // namespace

StopOnSignal::StopOnSignal() {
  g_stop.store(false);
  previous_int_ = std::signal(SIGINT, onStopSignal);
  previous_term_ = std::signal(SIGTERM, onStopSignal);
}

StopOnSignal::~StopOnSignal() {
  std::signal(SIGINT, previous_int_);
  std::signal(SIGTERM, previous_term_);
}

bool StopOnSignal::requested() const { return g_stop.load(); }

}  // namespace linework::apps
