// An agent: a name on the bus and a handler table, run by the main loop of the paper's
// Fig. 7 (He & Tatsuno, section IV.A): receive a message -> look its command up in the
// table -> run the function -> reply with the result.
//
// A handler returns the result message (its Sender is set to the agent's name). A
// handler that throws, or a command that is not in the table, makes the agent reject
// the command with the reason (the requester's AgentLink::request() returns
// RequestStatus::kRejected and the reason); the agent logs it and keeps running.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <linework/agents/bus.hpp>

namespace linework::agents {

class Agent {
 public:
  /// Gets the command (message and its sender), returns the result message.
  using Handler = std::function<Message(const Envelope& command)>;

  Agent(std::shared_ptr<BusContext> context, std::string name, const BusEndpoints& endpoints = {},
        const AgentLink::Options& options = {});

  const std::string& name() const { return link_.name(); }
  AgentLink& link() { return link_; }

  /// Adds (or replaces) the handler of `command`.
  void on(const std::string& command, Handler handler);
  std::vector<std::string> commands() const;

  /// One turn of the main loop: waits up to `timeout` for a command and handles it.
  /// Results and rejections addressed to this agent outside a request() are passed to
  /// the `unsolicited` callback if set. Returns false on timeout or bus shutdown.
  bool runOnce(std::chrono::duration<double> timeout);
  /// Runs the main loop until `stop` becomes true (checked every poll_period).
  void run(const std::atomic<bool>& stop,
           std::chrono::duration<double> poll_period = std::chrono::milliseconds(20));

  std::function<void(const Envelope&)> unsolicited;

  /// Commands handled, and commands rejected (unknown, or the handler threw).
  std::uint64_t handled() const { return handled_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  AgentLink link_;
  std::map<std::string, Handler> handlers_;
  std::uint64_t handled_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace linework::agents
