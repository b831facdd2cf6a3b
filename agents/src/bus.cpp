#include <atomic>
#include <charconv>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <linework/agents/bus.hpp>
#include <linework/models/log.hpp>

namespace linework::agents {

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kLog = "bus";
constexpr std::size_t kKeptRejections = 16;

std::string frameText(const zmq::message_t& frame) { return frame.to_string(); }

std::optional<Kind> parseKind(std::string_view text) {
  if (text == "cmd") return Kind::kCommand;
  if (text == "ack") return Kind::kAck;
  if (text == "result") return Kind::kResult;
  if (text == "reject") return Kind::kReject;
  return std::nullopt;
}

const char* wireKind(Kind kind) {
  switch (kind) {
    case Kind::kCommand:
      return "cmd";
    case Kind::kAck:
      return "ack";
    case Kind::kResult:
      return "result";
    case Kind::kReject:
      return "reject";
  }
  return "cmd";
}

std::optional<std::uint64_t> parseId(std::string_view text) {
  std::uint64_t id = 0;
  const auto* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, id);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) return std::nullopt;
  return id;
}

std::string rejectionText(const std::string& sender, const std::string& reason) {
  // The reason goes in one escaped field; a reason with control characters (it quotes
  // bad input) is cleaned so that the rejection itself always formats.
  std::string clean;
  for (char c : reason) {
    const auto u = static_cast<unsigned char>(c);
    clean += (u < 0x20 || u == 0x7F) ? '?' : c;
  }
  if (clean.size() > 1024) clean = clean.substr(0, 1024) + "...";
  return sender + "/Rejected/" + escapeField(clean);
}

int toMs(std::chrono::duration<double> d) {
  const double ms = std::chrono::duration<double, std::milli>(d).count();
  return ms <= 0 ? 0 : static_cast<int>(ms + 0.5);
}

void applyServerSecurity(zmq::socket_t& socket, const BusSecurity& security) {
  if (!security.enabled()) return;
  socket.set(zmq::sockopt::curve_server, 1);
  socket.set(zmq::sockopt::curve_secretkey, security.server_secret_key);
}

void applyClientSecurity(zmq::socket_t& socket, const BusSecurity& security) {
  if (!security.enabled()) return;
  socket.set(zmq::sockopt::curve_serverkey, security.server_public_key);
  socket.set(zmq::sockopt::curve_publickey, security.client_public_key);
  socket.set(zmq::sockopt::curve_secretkey, security.client_secret_key);
}

void checkKey(const std::string& key, const char* what) {
  if (key.size() != 40) {
    throw std::invalid_argument(std::string("bus security: ") + what +
                                " must be 40 characters of Z85 text, got " +
                                std::to_string(key.size()));
  }
}

zmq::context_t& ctx(const std::shared_ptr<BusContext>& context) {
  if (!context) throw std::invalid_argument("bus: no BusContext given");
  return *static_cast<zmq::context_t*>(context->native());
}

}  // namespace

BusEndpoints BusEndpoints::loopback(int first_port) {
  BusEndpoints e;
  e.commands = "tcp://127.0.0.1:" + std::to_string(first_port);
  e.state_in = "tcp://127.0.0.1:" + std::to_string(first_port + 1);
  e.state_out = "tcp://127.0.0.1:" + std::to_string(first_port + 2);
  return e;
}

std::pair<std::string, std::string> makeCurveKeyPair() {
  char public_key[41] = {};
  char secret_key[41] = {};
  if (zmq_curve_keypair(public_key, secret_key) != 0) {
    throw std::runtime_error(std::string("bus: cannot make a CURVE key pair: ") +
                             zmq_strerror(zmq_errno()));
  }
  return {public_key, secret_key};
}

std::string_view toString(Kind kind) {
  switch (kind) {
    case Kind::kCommand:
      return "command";
    case Kind::kAck:
      return "ack";
    case Kind::kResult:
      return "result";
    case Kind::kReject:
      return "reject";
  }
  return "unknown";
}

std::string_view toString(RequestStatus status) {
  switch (status) {
    case RequestStatus::kOk:
      return "ok";
    case RequestStatus::kRejected:
      return "rejected";
    case RequestStatus::kNoAck:
      return "no_ack";
    case RequestStatus::kTimeout:
      return "timeout";
    case RequestStatus::kAgentLost:
      return "agent_lost";
    case RequestStatus::kInvalid:
      return "invalid";
    case RequestStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------
struct BusContext::Impl {
  zmq::context_t context{1};
};

BusContext::BusContext() : impl_(std::make_unique<Impl>()) {}
BusContext::~BusContext() = default;
void* BusContext::native() { return &impl_->context; }

// ---------------------------------------------------------------------------------------
struct Broker::Impl {
  std::shared_ptr<BusContext> context;
  Options options;
  zmq::socket_t router;
  zmq::socket_t xsub;
  zmq::socket_t xpub;
  std::atomic<bool> stop{false};
  std::thread thread;
  mutable std::mutex stats_mutex;
  BrokerStats stats;
  BusEndpoints bound;

  std::string bind(zmq::socket_t& socket, const std::string& endpoint, const char* role) {
    socket.set(zmq::sockopt::linger, 0);
    applyServerSecurity(socket, options.security);
    try {
      socket.bind(endpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("bus: cannot bind the " + std::string(role) + " endpoint '" +
                               endpoint + "': " + e.what());
    }
    return socket.get(zmq::sockopt::last_endpoint);
  }

  void noteRejection(const std::string& reason) {
    log::warn(kLog, "rejected: " + reason);
    std::lock_guard lock(stats_mutex);
    ++stats.rejected;
    stats.last_rejections.push_back(reason);
    if (stats.last_rejections.size() > kKeptRejections) {
      stats.last_rejections.erase(stats.last_rejections.begin());
    }
  }

  void sendReject(const std::string& to, const std::string& id, const std::string& reason) {
    noteRejection(reason);
    std::vector<zmq::message_t> out;
    out.emplace_back(to);
    out.emplace_back(std::string("Bus"));
    out.emplace_back(std::string("reject"));
    out.emplace_back(id);
    out.emplace_back(rejectionText("Bus", reason));
    try {
      zmq::send_multipart(router, out, zmq::send_flags::dontwait);
    } catch (const zmq::error_t&) {
      // The sender itself is gone; nothing to tell.
    }
  }

  void routeCommandChannel() {
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(router, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
      return;
    }
    if (frames.empty()) return;
    const std::string from = frameText(frames[0]);
    if (frames.size() != 5) {
      sendReject(from, "0",
                 "malformed frame from '" + from +
                     "': expected 4 frames [to][kind][id][text], got " +
                     std::to_string(frames.size() - 1));
      return;
    }
    const std::string to = frameText(frames[1]);
    const std::string kind_text = frameText(frames[2]);
    const std::string id_text = frameText(frames[3]);
    if (!parseKind(kind_text)) {
      sendReject(from, "0",
                 "unknown message kind '" + kind_text.substr(0, 32) + "' from '" + from + "'");
      return;
    }
    if (!parseId(id_text)) {
      sendReject(
          from, "0",
          "correlation id '" + id_text.substr(0, 32) + "' from '" + from + "' is not a number");
      return;
    }
    const std::size_t bytes = frames[4].size();
    if (bytes > options.limits.max_bytes) {
      sendReject(from, id_text,
                 "message from '" + from + "' to '" + to + "' is " + std::to_string(bytes) +
                     " bytes, more than the limit of " + std::to_string(options.limits.max_bytes));
      return;
    }
    const std::string text = frameText(frames[4]);
    const ParsedMessage parsed = parseMessage(text, options.limits);
    if (!parsed.ok) {
      sendReject(from, id_text,
                 "malformed message from '" + from + "' at byte " + std::to_string(parsed.offset) +
                     ": " + parsed.error);
      return;
    }
    if (parsed.message.sender != from) {
      sendReject(from, id_text,
                 "message sender '" + parsed.message.sender + "' does not match the connection '" +
                     from + "'");
      return;
    }
    std::vector<zmq::message_t> out;
    out.emplace_back(to);
    out.emplace_back(from);
    out.push_back(std::move(frames[2]));
    out.push_back(std::move(frames[3]));
    out.push_back(std::move(frames[4]));
    // Counted before the send so that a peer that has the message also sees it counted.
    {
      std::lock_guard lock(stats_mutex);
      ++stats.routed;
    }
    try {
      zmq::send_multipart(router, out, zmq::send_flags::dontwait);
    } catch (const zmq::error_t& e) {
      {
        std::lock_guard lock(stats_mutex);
        --stats.routed;
      }
      if (e.num() == EHOSTUNREACH) {
        sendReject(from, id_text, "no agent named '" + to + "' is connected");
      } else {
        sendReject(from, id_text, "cannot deliver to '" + to + "': " + e.what());
      }
      return;
    }
  }

  void forward(zmq::socket_t& from, zmq::socket_t& to, bool count) {
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(from, std::back_inserter(frames), zmq::recv_flags::dontwait)) return;
    if (count) {  // counted before the send, as routed messages are
      std::lock_guard lock(stats_mutex);
      ++stats.state;
    }
    try {
      zmq::send_multipart(to, frames, zmq::send_flags::dontwait);
    } catch (const zmq::error_t&) {
      // PUB/SUB drops when a subscriber is slow; state is periodic.
    }
  }

  void run() {
    zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0},
                               {xsub.handle(), 0, ZMQ_POLLIN, 0},
                               {xpub.handle(), 0, ZMQ_POLLIN, 0}};
    while (!stop.load()) {
      try {
        zmq::poll(items, 3, std::chrono::milliseconds(20));
        if (items[0].revents & ZMQ_POLLIN) routeCommandChannel();
        if (items[1].revents & ZMQ_POLLIN) forward(xsub, xpub, true);
        if (items[2].revents & ZMQ_POLLIN) forward(xpub, xsub, false);  // subscriptions
      } catch (const zmq::error_t& e) {
        if (e.num() == ETERM) return;
        log::error(kLog, std::string("broker: ") + e.what());
      } catch (const std::exception& e) {
        log::error(kLog, std::string("broker: ") + e.what());
      }
    }
  }
};

Broker::Broker(std::shared_ptr<BusContext> context, const BusEndpoints& endpoints)
    : Broker(std::move(context), endpoints, Options{}) {}

Broker::Broker(std::shared_ptr<BusContext> context, const BusEndpoints& endpoints,
               const Options& options)
    : impl_(std::make_unique<Impl>()) {
  if (options.security.enabled()) {
    checkKey(options.security.server_public_key, "server_public_key");
    checkKey(options.security.server_secret_key, "server_secret_key");
  }
  impl_->context = context;
  impl_->options = options;
  auto& c = ctx(context);
  impl_->router = zmq::socket_t(c, zmq::socket_type::router);
  impl_->router.set(zmq::sockopt::router_mandatory, 1);
  impl_->xsub = zmq::socket_t(c, zmq::socket_type::xsub);
  impl_->xpub = zmq::socket_t(c, zmq::socket_type::xpub);
  impl_->bound.commands = impl_->bind(impl_->router, endpoints.commands, "commands");
  impl_->bound.state_in = impl_->bind(impl_->xsub, endpoints.state_in, "state_in");
  impl_->bound.state_out = impl_->bind(impl_->xpub, endpoints.state_out, "state_out");
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

Broker::~Broker() {
  impl_->stop = true;
  if (impl_->thread.joinable()) impl_->thread.join();
}

const BusEndpoints& Broker::endpoints() const { return impl_->bound; }

BrokerStats Broker::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

// ---------------------------------------------------------------------------------------
struct AgentLink::Impl {
  std::shared_ptr<BusContext> context;
  std::string name;
  Options options;
  zmq::socket_t dealer;
  zmq::socket_t pub;
  zmq::socket_t sub;
  bool sub_connected = false;
  BusEndpoints endpoints;
  std::uint64_t next_id = 1;
  std::deque<Envelope> pending;  // received while request() waited for something else
  std::atomic<bool> stop{false};
  std::thread heartbeat;

  void sendFrames(const std::string& to, Kind kind, std::uint64_t id, const std::string& text) {
    std::vector<zmq::message_t> out;
    out.emplace_back(to);
    out.emplace_back(std::string(wireKind(kind)));
    out.emplace_back(std::to_string(id));
    out.emplace_back(text);
    zmq::send_multipart(dealer, out);
  }

  // Reads one command-channel message within `timeout_ms`; acknowledges commands and
  // rejects commands that do not parse. Returns false on timeout.
  bool readOne(Envelope& out, int timeout_ms) {
    zmq::pollitem_t item{dealer.handle(), 0, ZMQ_POLLIN, 0};
    const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      zmq::poll(&item, 1, std::max(left, std::chrono::milliseconds(0)));
      if (!(item.revents & ZMQ_POLLIN)) return false;
      std::vector<zmq::message_t> frames;
      if (!zmq::recv_multipart(dealer, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        continue;
      }
      if (frames.size() != 4) {
        log::warn(kLog, name + ": dropped a malformed frame set of " +
                            std::to_string(frames.size()) + " frames");
        continue;
      }
      Envelope e;
      e.peer = frameText(frames[0]);
      const auto kind = parseKind(frameText(frames[1]));
      const auto id = parseId(frameText(frames[2]));
      if (!kind || !id) {
        log::warn(kLog, name + ": dropped a message with a bad kind or id from '" + e.peer + "'");
        continue;
      }
      e.kind = *kind;
      e.id = *id;
      e.text = frameText(frames[3]);
      const ParsedMessage parsed = parseMessage(e.text, options.limits);
      if (parsed.ok) e.message = parsed.message;
      if (e.kind == Kind::kCommand) {
        if (!parsed.ok) {
          const std::string reason = name + " cannot parse the command from '" + e.peer +
                                     "' at byte " + std::to_string(parsed.offset) + ": " +
                                     parsed.error;
          log::warn(kLog, reason);
          sendFrames(e.peer, Kind::kReject, e.id, rejectionText(name, reason));
          continue;
        }
        sendFrames(e.peer, Kind::kAck, e.id, name + "/Ack/" + std::to_string(e.id));
      }
      out = std::move(e);
      return true;
    }
  }

  void beatLoop(BusEndpoints eps) {
    zmq::socket_t beat(ctx(context), zmq::socket_type::pub);
    beat.set(zmq::sockopt::linger, 0);
    applyClientSecurity(beat, options.security);
    beat.connect(eps.state_in);
    std::uint64_t sequence = 0;
    const auto period = std::chrono::duration<double>(options.heartbeat_period_s);
    auto next = Clock::now();
    while (!stop.load()) {
      std::vector<zmq::message_t> out;
      out.emplace_back(std::string("heartbeat"));
      out.emplace_back(name + "/Heartbeat/" + std::to_string(sequence++));
      try {
        zmq::send_multipart(beat, out, zmq::send_flags::dontwait);
      } catch (const zmq::error_t& e) {
        if (e.num() == ETERM) return;
      }
      next += std::chrono::duration_cast<Clock::duration>(period);
      while (!stop.load() && Clock::now() < next) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  }
};

AgentLink::AgentLink(std::shared_ptr<BusContext> context, std::string name,
                     const BusEndpoints& endpoints)
    : AgentLink(std::move(context), std::move(name), endpoints, Options{}) {}

AgentLink::AgentLink(std::shared_ptr<BusContext> context, std::string name,
                     const BusEndpoints& endpoints, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  if (!isValidName(name)) {
    throw std::invalid_argument("bus: agent name '" + name +
                                "' is not a valid message name (letters, digits, - _ .)");
  }
  if (!(options.heartbeat_period_s > 0) || !(options.ack_timeout_s > 0)) {
    throw std::invalid_argument("bus: heartbeat_period_s and ack_timeout_s must be > 0");
  }
  if (options.security.enabled()) {
    checkKey(options.security.server_public_key, "server_public_key");
    checkKey(options.security.client_public_key, "client_public_key");
    checkKey(options.security.client_secret_key, "client_secret_key");
  }
  impl_->context = context;
  impl_->name = std::move(name);
  impl_->options = options;
  impl_->endpoints = endpoints;
  auto& c = ctx(context);
  impl_->dealer = zmq::socket_t(c, zmq::socket_type::dealer);
  impl_->dealer.set(zmq::sockopt::routing_id, impl_->name);
  impl_->dealer.set(zmq::sockopt::linger, 0);
  applyClientSecurity(impl_->dealer, options.security);
  impl_->dealer.connect(endpoints.commands);
  impl_->pub = zmq::socket_t(c, zmq::socket_type::pub);
  impl_->pub.set(zmq::sockopt::linger, 0);
  applyClientSecurity(impl_->pub, options.security);
  impl_->pub.connect(endpoints.state_in);
  impl_->heartbeat = std::thread([impl = impl_.get(), endpoints] { impl->beatLoop(endpoints); });
}

AgentLink::~AgentLink() {
  impl_->stop = true;
  if (impl_->heartbeat.joinable()) impl_->heartbeat.join();
}

const std::string& AgentLink::name() const { return impl_->name; }

std::uint64_t AgentLink::sendRaw(const std::string& to, const std::string& text) {
  const std::uint64_t id = impl_->next_id++;
  impl_->sendFrames(to, Kind::kCommand, id, text);
  return id;
}

std::uint64_t AgentLink::send(const std::string& to, const Message& message) {
  return sendRaw(to, formatMessage(message, impl_->options.limits));
}

RequestResult AgentLink::request(const std::string& to, const Message& message,
                                 std::chrono::duration<double> result_timeout,
                                 const HeartbeatMonitor* monitor,
                                 const std::function<bool()>& cancelled) {
  RequestResult r;
  std::uint64_t id = 0;
  try {
    id = send(to, message);
  } catch (const std::invalid_argument& e) {
    r.status = RequestStatus::kInvalid;
    r.reason = e.what();
    return r;
  }
  const auto start = Clock::now();
  const auto ack_deadline =
      start + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(impl_->options.ack_timeout_s));
  const auto result_deadline = start + std::chrono::duration_cast<Clock::duration>(result_timeout);
  bool acked = false;
  for (;;) {
    const auto deadline = acked ? result_deadline : std::min(ack_deadline, result_deadline);
    const auto now = Clock::now();
    if (now >= deadline) {
      if (!acked) {
        r.status = RequestStatus::kNoAck;
        r.reason = "no acknowledgement from '" + to + "' within " +
                   std::to_string(impl_->options.ack_timeout_s) + " s";
      } else {
        r.status = RequestStatus::kTimeout;
        r.reason = "'" + to + "' acknowledged " + message.command + " but sent no result within " +
                   std::to_string(result_timeout.count()) + " s";
      }
      return r;
    }
    if (cancelled && cancelled()) {
      try {
        send(to, Message{impl_->name, "Abort", {message.command}});
      } catch (const std::exception&) {
        // The abort is best effort; the requester stops waiting either way.
      }
      r.status = RequestStatus::kCancelled;
      r.reason = message.command + " on '" + to + "' cancelled by " + impl_->name;
      return r;
    }
    if (monitor && acked && monitor->lost(to)) {
      r.status = RequestStatus::kAgentLost;
      r.reason = "agent '" + to + "' stopped sending heartbeats (silent for more than " +
                 std::to_string(monitor->lossThreshold_s()) + " s) while running " +
                 message.command;
      return r;
    }
    const int wait_ms = std::min(cancelled ? 10 : 50,
                                 std::max(1, toMs(std::chrono::duration<double>(deadline - now))));
    Envelope e;
    if (!impl_->readOne(e, wait_ms)) continue;
    if (e.id == id && e.peer == to && e.kind == Kind::kAck) {
      acked = true;
      continue;
    }
    if (e.id == id && e.kind == Kind::kReject) {
      r.status = RequestStatus::kRejected;
      const ParsedMessage p = parseMessage(e.text);
      r.reason = p.ok && !p.message.fields.empty() ? p.message.fields.back() : e.text;
      return r;
    }
    if (e.id == id && e.peer == to && e.kind == Kind::kResult) {
      r.status = RequestStatus::kOk;
      r.result = e.message;
      return r;
    }
    if (e.kind == Kind::kAck) continue;  // a late acknowledgement of an earlier request
    impl_->pending.push_back(std::move(e));
  }
}

ReceiveStatus AgentLink::receive(Envelope& out, std::chrono::duration<double> timeout) {
  if (!impl_->pending.empty()) {
    out = std::move(impl_->pending.front());
    impl_->pending.pop_front();
    return ReceiveStatus::kOk;
  }
  try {
    return impl_->readOne(out, toMs(timeout)) ? ReceiveStatus::kOk : ReceiveStatus::kTimeout;
  } catch (const zmq::error_t& e) {
    if (e.num() == ETERM) return ReceiveStatus::kClosed;
    throw;
  }
}

void AgentLink::reply(const Envelope& command, const Message& result) {
  impl_->sendFrames(command.peer, Kind::kResult, command.id,
                    formatMessage(result, impl_->options.limits));
}

void AgentLink::reject(const Envelope& command, const std::string& reason) {
  impl_->sendFrames(command.peer, Kind::kReject, command.id, rejectionText(impl_->name, reason));
}

void AgentLink::publish(const std::string& topic, const Message& message) {
  std::vector<zmq::message_t> out;
  out.emplace_back(topic);
  out.emplace_back(formatMessage(message, impl_->options.limits));
  zmq::send_multipart(impl_->pub, out, zmq::send_flags::dontwait);
}

void AgentLink::subscribe(const std::string& prefix) {
  if (!impl_->sub_connected) {
    impl_->sub = zmq::socket_t(ctx(impl_->context), zmq::socket_type::sub);
    impl_->sub.set(zmq::sockopt::linger, 0);
    applyClientSecurity(impl_->sub, impl_->options.security);
    impl_->sub.connect(impl_->endpoints.state_out);
    impl_->sub_connected = true;
  }
  impl_->sub.set(zmq::sockopt::subscribe, prefix);
}

std::optional<std::pair<std::string, Message>> AgentLink::receiveState(
    std::chrono::duration<double> timeout) {
  if (!impl_->sub_connected) return std::nullopt;
  zmq::pollitem_t item{impl_->sub.handle(), 0, ZMQ_POLLIN, 0};
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    zmq::poll(&item, 1, std::max(left, std::chrono::milliseconds(0)));
    if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(impl_->sub, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
      continue;
    }
    if (frames.size() != 2) continue;
    const ParsedMessage parsed = parseMessage(frameText(frames[1]), impl_->options.limits);
    if (!parsed.ok) {
      log::warn(kLog, impl_->name + ": dropped malformed state on '" + frameText(frames[0]) +
                          "': " + parsed.error);
      continue;
    }
    return std::make_pair(frameText(frames[0]), parsed.message);
  }
}

// ---------------------------------------------------------------------------------------
struct HeartbeatMonitor::Impl {
  zmq::socket_t sub;
  double period_s = 0.1;
  int misses = 3;
  std::map<std::string, Clock::time_point> last_heard;
};

HeartbeatMonitor::HeartbeatMonitor(std::shared_ptr<BusContext> context,
                                   const BusEndpoints& endpoints, double period_s, int misses,
                                   const BusSecurity& security)
    : impl_(std::make_unique<Impl>()) {
  if (!(period_s > 0) || misses < 1) {
    throw std::invalid_argument("heartbeat monitor: period_s must be > 0 and misses >= 1");
  }
  impl_->period_s = period_s;
  impl_->misses = misses;
  impl_->sub = zmq::socket_t(ctx(context), zmq::socket_type::sub);
  impl_->sub.set(zmq::sockopt::linger, 0);
  applyClientSecurity(impl_->sub, security);
  impl_->sub.connect(endpoints.state_out);
  impl_->sub.set(zmq::sockopt::subscribe, "heartbeat");
}

HeartbeatMonitor::~HeartbeatMonitor() = default;

void HeartbeatMonitor::poll() const {
  for (;;) {
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(impl_->sub, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
      return;
    }
    if (frames.size() != 2) continue;
    const ParsedMessage parsed = parseMessage(frameText(frames[1]));
    if (!parsed.ok || parsed.message.command != "Heartbeat") continue;
    impl_->last_heard[parsed.message.sender] = Clock::now();
  }
}

double HeartbeatMonitor::lossThreshold_s() const { return impl_->misses * impl_->period_s; }

bool HeartbeatMonitor::lost(const std::string& agent) const {
  poll();
  const auto it = impl_->last_heard.find(agent);
  if (it == impl_->last_heard.end()) return false;
  return std::chrono::duration<double>(Clock::now() - it->second).count() > lossThreshold_s();
}

bool HeartbeatMonitor::alive(const std::string& agent) const {
  poll();
  const auto it = impl_->last_heard.find(agent);
  if (it == impl_->last_heard.end()) return false;
  return std::chrono::duration<double>(Clock::now() - it->second).count() <= lossThreshold_s();
}

std::map<std::string, double> HeartbeatMonitor::silence() const {
  poll();
  std::map<std::string, double> out;
  const auto now = Clock::now();
  for (const auto& [agent, t] : impl_->last_heard) {
    out[agent] = std::chrono::duration<double>(now - t).count();
  }
  return out;
}

}  // namespace linework::agents
