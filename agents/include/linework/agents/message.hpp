// The agents' message: the paper's character message `Sender/Command/Contents`
// (He & Tatsuno, section IV: "put the character / into the middle of MyAgentName,
// CommandName and Contents"), e.g. `Man-machineInterface/TaskInstruction/InsertBolt`.
//
// Grammar (bytes):
//   message  = name "/" name [ "/" contents ]
//   name     = 1*( ALPHA / DIGIT / "-" / "_" / "." )      ; sender and command
//   contents = field *( "/" field )                      ; the command's parameters
//   field    = *( char / "\/" / "\\" )                    ; may be empty
//   char     = any byte >= 0x20 except "/", "\" and 0x7F   ; UTF-8 passes through
//
// Values that contain "/" or "\": a field writes a slash as "\/" and a backslash
// as "\\"; no other escape exists, so "\n" or a trailing "\" is an error. A
// message with no escapes is exactly the paper's text, so paper messages parse as
// they are. Control characters (newline, NUL, tab ...) are rejected: one message
// is one line.
//
// Size: a message longer than MessageLimits::max_bytes (default 8192 bytes) is
// rejected before it is parsed. The paper's command table holds 300 characters a
// line; 8 KiB leaves room for a pose with its 6x6 covariance at full precision.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace linework::agents {

struct Message {
  std::string sender;               ///< Agent name, e.g. "Man-machineInterface".
  std::string command;              ///< e.g. "TaskInstruction", "TrajectoryMoveP".
  std::vector<std::string> fields;  ///< Contents split at unescaped "/", unescaped.

  bool operator==(const Message&) const = default;
};

struct MessageLimits {
  std::size_t max_bytes = 8192;
  std::size_t max_fields = 256;
};

/// Outcome of parsing. On failure `message` is empty, `error` says why and
/// `offset` is the 0-based byte offset in the text where the problem is.
struct ParsedMessage {
  bool ok = false;
  Message message;
  std::string error;
  std::size_t offset = 0;
};

/// Parses one message; never throws.
ParsedMessage parseMessage(std::string_view text, const MessageLimits& limits = {});

/// Formats a message, escaping "/" and "\" inside fields. Throws
/// std::invalid_argument when the sender or command is not a valid name, a field
/// holds a control character, or the text would exceed the limits.
std::string formatMessage(const Message& message, const MessageLimits& limits = {});

/// Escapes one field ("/" -> "\/", "\" -> "\\").
std::string escapeField(std::string_view value);

/// The contents part as the paper writes it: escaped fields joined by "/".
std::string joinFields(const std::vector<std::string>& fields);

/// True for a valid sender/command name (see the grammar above).
bool isValidName(std::string_view name);

}  // namespace linework::agents
