// The message bus the agents talk through (DESIGN.md section 7): ZeroMQ, one code path
// whether the agents share a process (inproc://, the default) or run on several
// machines (tcp://).
//
// Topology. One Broker binds three sockets; every agent's AgentLink connects to them:
//   commands   ROUTER (broker)  <->  DEALER (agent, routing id = agent name)
//              point-to-point commands, acknowledgements, results, rejections
//   state_in   XSUB (broker)    <-   PUB (agent)    state an agent publishes
//   state_out  XPUB (broker)    ->   SUB (agent)    state an agent subscribes to
// The broker forwards state from state_in to state_out unchanged (a ZeroMQ proxy).
//
// Wire format of a command-channel message, as ZeroMQ multipart frames:
//   agent -> broker:  [to] [kind] [id] [text]
//   broker -> agent:  [from] [kind] [id] [text]      (the ROUTER adds/strips the identity)
// where `to`/`from` are agent names, `kind` is one of
//   "cmd"     a command; the receiving link acknowledges it at once ("ack")
//   "ack"     the command with this id was received by the named agent
//   "result"  the command with this id finished; text is the result message
//   "reject"  the broker or the receiver refused the message with this id; text is
//             "<Bus or receiver>/Rejected/<reason>"
// `id` is the sender's correlation number in decimal, and `text` is the paper's
// character message `Sender/Command/Contents` (agents/message.hpp). The message text
// is exactly the paper's; framing and correlation live in separate frames.
//
// What the broker refuses (each rejection goes back to the sender as "reject", is
// logged, counted in BrokerStats, and the broker keeps running):
//  - a malformed multipart (wrong frame count, unknown kind, id not a number);
//  - text larger than MessageLimits::max_bytes, or text that does not parse;
//  - a message whose Sender field differs from the connection's agent name (spoofing);
//  - an unknown or disconnected destination ("no agent named 'X' is connected").
//
// Heartbeats. Every AgentLink publishes `<Name>/Heartbeat/<sequence>` on the state
// topic "heartbeat" every heartbeat_period_s, from a thread of its own with its own PUB
// socket: an agent busy in a long command keeps beating, a process that dies stops. A
// HeartbeatMonitor subscribes to them and declares an agent lost once it has been silent for more
// than `misses` periods (default 3). A request to an agent that the monitor declares lost ends with
// RequestStatus::kAgentLost.
//
// CURVE. When BusSecurity holds keys, the broker's sockets are CURVE servers and every
// link must present the broker's public key and its own key pair; links without them
// cannot connect. Keys are Z85 text (40 characters), as zmq_curve_keypair() makes them.
//
// Threading: a Broker runs its own thread. An AgentLink belongs to one thread (ZeroMQ
// sockets are not thread-safe); create one link per agent thread. All links and the
// broker of one process share one BusContext (inproc:// needs a shared context).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <linework/agents/message.hpp>

namespace linework::agents {

/// Where the broker binds and the links connect. Defaults are in-process.
struct BusEndpoints {
  std::string commands = "inproc://linework-commands";
  std::string state_in = "inproc://linework-state-in";
  std::string state_out = "inproc://linework-state-out";

  /// Loopback TCP endpoints on three consecutive ports from `first_port`.
  static BusEndpoints loopback(int first_port);
};

/// Optional CURVE authentication and encryption (all keys Z85, 40 characters).
struct BusSecurity {
  std::string server_public_key;  ///< The broker's public key (broker and links).
  std::string server_secret_key;  ///< The broker's secret key (broker only).
  std::string client_public_key;  ///< This link's key pair (links only).
  std::string client_secret_key;

  bool enabled() const { return !server_public_key.empty(); }
};

/// A fresh CURVE key pair (public, secret) in Z85. Throws std::runtime_error when the
/// ZeroMQ library was built without CURVE.
std::pair<std::string, std::string> makeCurveKeyPair();

/// The ZeroMQ context shared by a process's broker and links.
class BusContext {
 public:
  BusContext();
  ~BusContext();
  BusContext(const BusContext&) = delete;
  BusContext& operator=(const BusContext&) = delete;
  void* native();  ///< The zmq::context_t (for implementations).

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct BrokerStats {
  std::uint64_t routed = 0;                  ///< Command-channel messages delivered.
  std::uint64_t rejected = 0;                ///< Messages refused (see the file comment).
  std::uint64_t state = 0;                   ///< State messages forwarded.
  std::vector<std::string> last_rejections;  ///< The latest reasons, oldest first (<= 16).
};

/// Routes commands between agents and forwards published state.
class Broker {
 public:
  struct Options {
    MessageLimits limits;
    BusSecurity security;
  };
  /// Binds the endpoints (throws std::runtime_error naming the endpoint when one cannot
  /// be bound, e.g. a TCP port in use) and starts the routing thread.
  Broker(std::shared_ptr<BusContext> context, const BusEndpoints& endpoints,
         const Options& options);
  Broker(std::shared_ptr<BusContext> context, const BusEndpoints& endpoints = {});
  ~Broker();  ///< Stops the thread and closes the sockets.
  Broker(const Broker&) = delete;
  Broker& operator=(const Broker&) = delete;

  BrokerStats stats() const;
  /// The endpoints as bound: a wildcard port ("tcp://127.0.0.1:*") is resolved to the
  /// port the system chose, so links can connect to it.
  const BusEndpoints& endpoints() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

enum class Kind { kCommand, kAck, kResult, kReject };
std::string_view toString(Kind kind);

/// One message received on the command channel.
struct Envelope {
  std::string peer;  ///< The other agent ("Bus" for the broker's rejections).
  Kind kind = Kind::kCommand;
  std::uint64_t id = 0;  ///< Correlation id chosen by the command's sender.
  std::string text;      ///< The raw text as received.
  Message message;       ///< Parsed text (empty for rejections that do not parse).
};

enum class ReceiveStatus { kOk, kTimeout, kClosed };

enum class RequestStatus {
  kOk,         ///< The result arrived; see RequestResult::result.
  kRejected,   ///< The broker or the receiver refused the command; see `reason`.
  kNoAck,      ///< No acknowledgement within ack_timeout: the agent is not there.
  kTimeout,    ///< Acknowledged, but no result within the result timeout.
  kAgentLost,  ///< The receiver stopped sending heartbeats while we waited.
  kInvalid,    ///< The message could not be formatted (see `reason`).
  kCancelled,  ///< The requester's `cancelled` callback said stop; an Abort was sent.
};
std::string_view toString(RequestStatus status);

struct RequestResult {
  RequestStatus status = RequestStatus::kInvalid;
  Message result;      ///< The result message (kOk).
  std::string reason;  ///< Why it did not succeed, in words.
};

class HeartbeatMonitor;

/// One agent's connection to the bus.
class AgentLink {
 public:
  struct Options {
    double heartbeat_period_s = 0.1;
    double ack_timeout_s = 1.0;
    MessageLimits limits;
    BusSecurity security;
  };
  /// `name` must be a valid message name (isValidName); it is the routing id.
  AgentLink(std::shared_ptr<BusContext> context, std::string name, const BusEndpoints& endpoints,
            const Options& options);
  AgentLink(std::shared_ptr<BusContext> context, std::string name,
            const BusEndpoints& endpoints = {});
  ~AgentLink();
  AgentLink(const AgentLink&) = delete;
  AgentLink& operator=(const AgentLink&) = delete;

  const std::string& name() const;

  /// Sends a command to agent `to` and returns its correlation id (no waiting).
  /// Throws std::invalid_argument when the message cannot be formatted.
  std::uint64_t send(const std::string& to, const Message& message);
  /// Sends raw text as a command (for tests of the broker's checks).
  std::uint64_t sendRaw(const std::string& to, const std::string& text);
  /// Sends a command and waits: first for its acknowledgement (ack_timeout_s), then for
  /// its result (result_timeout). Other messages arriving meanwhile are queued for
  /// receive(). With a monitor, a receiver that goes silent ends the wait (kAgentLost).
  /// With `cancelled`, polled every few milliseconds: once it returns true the link
  /// sends `<name>/Abort/<command>` to the receiver and returns kCancelled.
  RequestResult request(const std::string& to, const Message& message,
                        std::chrono::duration<double> result_timeout,
                        const HeartbeatMonitor* monitor = nullptr,
                        const std::function<bool()>& cancelled = {});

  /// The next incoming command, result or rejection. Commands are acknowledged
  /// automatically on receipt (so a command waiting behind a long one is acknowledged
  /// only when the agent reads it); a command whose text does not parse is rejected back to
  /// its sender (logged) and not returned.
  ReceiveStatus receive(Envelope& out, std::chrono::duration<double> timeout);
  /// Sends the result of a received command back to its sender.
  void reply(const Envelope& command, const Message& result);
  /// Refuses a received command; the sender's request() ends with kRejected.
  void reject(const Envelope& command, const std::string& reason);

  /// Publishes state on `topic` (e.g. "robot_state", "tracked_pose").
  void publish(const std::string& topic, const Message& message);
  /// Starts receiving state published on topics starting with `prefix`.
  void subscribe(const std::string& prefix);
  /// The next state message (topic, message) or nullopt after `timeout`.
  std::optional<std::pair<std::string, Message>> receiveState(
      std::chrono::duration<double> timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Watches the agents' heartbeats (owns its own SUB socket; use from one thread).
class HeartbeatMonitor {
 public:
  HeartbeatMonitor(std::shared_ptr<BusContext> context, const BusEndpoints& endpoints,
                   double period_s = 0.1, int misses = 3, const BusSecurity& security = {});
  ~HeartbeatMonitor();
  HeartbeatMonitor(const HeartbeatMonitor&) = delete;
  HeartbeatMonitor& operator=(const HeartbeatMonitor&) = delete;

  /// Reads the heartbeats that arrived (non-blocking). Called by the query functions.
  void poll() const;
  /// True once `agent` has been heard and then silent for more than misses * period_s.
  bool lost(const std::string& agent) const;
  /// True if `agent` has been heard within misses * period_s.
  bool alive(const std::string& agent) const;
  /// Every agent heard so far, with the seconds since its last heartbeat.
  std::map<std::string, double> silence() const;
  double lossThreshold_s() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linework::agents
