// Relaying the task planner's requests (relay.hpp).
#include <linework/agents/bus_dispatcher.hpp>
#include <linework/agents/relay.hpp>
#include <linework/models/log.hpp>

namespace linework::agents {
namespace {

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

}  // namespace

RelayDispatcher::RelayDispatcher(std::string self, const tasks::CommandRegistry& local)
    : self_(std::move(self)), local_(local) {}

tasks::CommandResult RelayDispatcher::dispatch(const tasks::CommandLine& line,
                                               const tasks::CancelToken& cancel) {
  if (line.agent == self_) return local_.run(line, cancel);  // Wait runs here
  // The line's fields as written (the receiver types them again).
  const ParsedMessage parsed = parseMessage(self_ + "/" + line.text);
  const Message command{self_, line.command,
                        parsed.ok ? parsed.message.fields : std::vector<std::string>{}};
  return commandResult(request(line.agent, command, std::chrono::seconds(900), &cancel, false),
                       line.agent);
}

RequestResult RelayDispatcher::request(const std::string& to, const Message& message,
                                       std::chrono::duration<double> timeout,
                                       const tasks::CancelToken* cancel, bool only_if_alive) {
  auto job = std::make_shared<Job>();
  job->to = to;
  job->message = message;
  job->timeout = timeout;
  job->cancel = cancel;
  job->only_if_alive = only_if_alive;
  std::future<RequestResult> result = job->done.get_future();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(job);
  }
  return result.get();
}

std::shared_ptr<RelayDispatcher::Job> RelayDispatcher::next() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) return nullptr;
  auto job = queue_.front();
  queue_.pop_front();
  return job;
}

RelayPump::RelayPump(AgentLink& link, const HeartbeatMonitor& monitor, RelayDispatcher& relay,
                     double ack_timeout_s)
    : link_(link), monitor_(monitor), relay_(relay), ack_timeout_s_(ack_timeout_s) {}

void RelayPump::poll() {
  if (!job_) start();
  if (!job_) return;
  const auto now = Clock::now();
  RequestResult r;
  if (!acked_ && now >= start_ + seconds(ack_timeout_s_)) {
    r.status = RequestStatus::kNoAck;
    r.reason = "no acknowledgement from '" + job_->to + "' within " +
               std::to_string(ack_timeout_s_) + " s";
  } else if (now >= start_ + seconds(job_->timeout.count())) {
    r.status = RequestStatus::kTimeout;
    r.reason = "'" + job_->to + "' acknowledged " + job_->message.command +
               " but sent no result within " + std::to_string(job_->timeout.count()) + " s";
  } else if (job_->cancel && job_->cancel->cancelled()) {
    try {
      link_.send(job_->to, Message{link_.name(), "Abort", {job_->message.command}});
    } catch (const std::exception&) {
      // Best effort, as AgentLink::request.
    }
    r.status = RequestStatus::kCancelled;
    r.reason = job_->message.command + " on '" + job_->to + "' cancelled by " + link_.name();
  } else if (acked_ && monitor_.lost(job_->to)) {
    r.status = RequestStatus::kAgentLost;
    r.reason = "agent '" + job_->to + "' stopped sending heartbeats (silent for more than " +
               std::to_string(monitor_.lossThreshold_s()) + " s) while running " +
               job_->message.command;
  } else {
    return;
  }
  finish(std::move(r));
}

void RelayPump::onReply(const Envelope& e) {
  if (!job_ || e.id != id_) return;
  if (e.kind == Kind::kAck && e.peer == job_->to) {
    acked_ = true;
  } else if (e.kind == Kind::kReject) {
    RequestResult r;
    r.status = RequestStatus::kRejected;
    const ParsedMessage p = parseMessage(e.text);
    r.reason = p.ok && !p.message.fields.empty() ? p.message.fields.back() : e.text;
    finish(std::move(r));
  } else if (e.kind == Kind::kResult && e.peer == job_->to) {
    RequestResult r;
    r.status = RequestStatus::kOk;
    r.result = e.message;
    finish(std::move(r));
  }
}

void RelayPump::start() {
  job_ = relay_.next();
  if (!job_) return;
  acked_ = false;
  start_ = Clock::now();
  if (job_->only_if_alive && !monitor_.alive(job_->to)) {
    RequestResult r;
    r.status = RequestStatus::kNoAck;
    r.reason = "'" + job_->to + "' is not running";
    finish(std::move(r));
    return;
  }
  try {
    id_ = link_.send(job_->to, job_->message);
  } catch (const std::invalid_argument& ex) {
    RequestResult r;
    r.status = RequestStatus::kInvalid;
    r.reason = ex.what();
    finish(std::move(r));
  }
}

void RelayPump::finish(RequestResult r) {
  job_->done.set_value(std::move(r));
  job_.reset();
}

void notify(Agent& agent, const std::vector<std::string>& to, const std::string& command,
            const std::vector<std::string>& fields) {
  for (const auto& t : to) {
    if (t == agent.name()) continue;
    try {
      agent.link().send(t, Message{agent.name(), command, fields});
    } catch (const std::exception& e) {
      log::warn("agents", agent.name() + ": cannot send " + command + " to " + t + ": " + e.what());
    }
  }
}

}  // namespace linework::agents
