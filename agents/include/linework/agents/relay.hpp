// Relaying a task planner's bus requests to the thread that owns the link.
//
// tasks::TaskPlanner::execute() runs a command table on a worker thread, but a ZeroMQ
// socket belongs to one thread: the agent's. RelayDispatcher is the planner's
// tasks::CommandDispatcher on the worker side (each request is queued and the worker
// blocks on its result); RelayPump, polled by the agent's main loop between its own
// messages, sends the queued request and turns the acknowledgement, result, rejection,
// timeout, cancellation or lost heartbeats into the same outcomes and texts as
// AgentLink::request(). One request at a time (the planner is sequential).
//
// notify() sends fire-and-forget updates (their acknowledgements come back as unsolicited
// messages, which the sender ignores).
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus.hpp>
#include <linework/tasks/planner.hpp>
#include <linework/tasks/registry.hpp>

namespace linework::agents {

class RelayDispatcher final : public tasks::CommandDispatcher {
 public:
  struct Job {
    std::string to;
    Message message;
    std::chrono::duration<double> timeout{0};
    const tasks::CancelToken* cancel = nullptr;
    bool only_if_alive = false;
    std::promise<RequestResult> done;
  };

  /// Lines for `self` run in `local` (e.g. Wait) on the worker thread.
  RelayDispatcher(std::string self, const tasks::CommandRegistry& local);

  /// The line's fields as written go to line.agent (which types them again); the outcome
  /// maps onto a CommandResult as BusDispatcher's does.
  tasks::CommandResult dispatch(const tasks::CommandLine& line,
                                const tasks::CancelToken& cancel) override;

  /// From the worker thread: blocks until the agent's thread has the result.
  RequestResult request(const std::string& to, const Message& message,
                        std::chrono::duration<double> timeout, const tasks::CancelToken* cancel,
                        bool only_if_alive);

  /// From the agent's thread: the next request to make, if any.
  std::shared_ptr<Job> next();

 private:
  std::string self_;
  const tasks::CommandRegistry& local_;
  std::mutex mutex_;
  std::deque<std::shared_ptr<Job>> queue_;
};

class RelayPump {
 public:
  RelayPump(AgentLink& link, const HeartbeatMonitor& monitor, RelayDispatcher& relay,
            double ack_timeout_s);
  /// Starts the next request; checks deadlines, cancellation and heartbeats.
  void poll();
  /// A result, rejection or acknowledgement that came in outside a request().
  void onReply(const Envelope& e);

 private:
  using Clock = std::chrono::steady_clock;
  void start();
  void finish(RequestResult r);

  AgentLink& link_;
  const HeartbeatMonitor& monitor_;
  RelayDispatcher& relay_;
  double ack_timeout_s_;
  std::shared_ptr<RelayDispatcher::Job> job_;
  std::uint64_t id_ = 0;
  bool acked_ = false;
  Clock::time_point start_;
};

/// Sends `command` with `fields` to each of `to` but `agent` itself; a send that fails is
/// logged and skipped.
void notify(Agent& agent, const std::vector<std::string>& to, const std::string& command,
            const std::vector<std::string>& fields);

}  // namespace linework::agents
