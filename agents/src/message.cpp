#include <stdexcept>

#include <linework/agents/message.hpp>

namespace linework::agents {

namespace {

bool isNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_' || c == '.';
}

bool isControl(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x20 || u == 0x7F;
}

ParsedMessage failure(std::string why, std::size_t offset) {
  ParsedMessage r;
  r.error = std::move(why);
  r.offset = offset;
  return r;
}

std::string describeByte(char c) {
  static const char* hex = "0123456789ABCDEF";
  const auto u = static_cast<unsigned char>(c);
  return std::string("0x") + hex[u >> 4] + hex[u & 15];
}

}  // namespace

bool isValidName(std::string_view name) {
  if (name.empty()) return false;
  for (char c : name)
    if (!isNameChar(c)) return false;
  return true;
}

std::string escapeField(std::string_view value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '/' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

std::string joinFields(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out += '/';
    out += escapeField(fields[i]);
  }
  return out;
}

ParsedMessage parseMessage(std::string_view text, const MessageLimits& limits) {
  if (text.size() > limits.max_bytes) {
    return failure("message is " + std::to_string(text.size()) + " bytes, more than the limit of " +
                       std::to_string(limits.max_bytes),
                   limits.max_bytes);
  }
  ParsedMessage r;
  std::size_t i = 0;
  // Sender and command.
  for (int part = 0; part < 2; ++part) {
    const std::size_t start = i;
    while (i < text.size() && text[i] != '/') {
      if (!isNameChar(text[i])) {
        return failure(
            std::string(part == 0 ? "sender" : "command") + " has the character " +
                (isControl(text[i]) ? describeByte(text[i]) : "'" + std::string(1, text[i]) + "'") +
                "; names use letters, digits, '-', '_' and '.'",
            i);
      }
      ++i;
    }
    if (i == start) {
      return failure(
          part == 0 ? "empty sender" : "empty command (expected Sender/Command/Contents)", i);
    }
    (part == 0 ? r.message.sender : r.message.command) = std::string(text.substr(start, i - start));
    if (part == 0) {
      if (i == text.size()) return failure("no command (expected Sender/Command/Contents)", i);
      ++i;  // skip '/'
    }
  }
  if (i == text.size()) {
    r.ok = true;  // "Sender/Command" with no contents
    return r;
  }
  ++i;  // the '/' before the contents
  std::string field;
  std::size_t field_start = i;
  for (; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == '/') {
      if (r.message.fields.size() == limits.max_fields) {
        return failure("more than " + std::to_string(limits.max_fields) + " fields", field_start);
      }
      r.message.fields.push_back(std::move(field));
      field.clear();
      field_start = i + 1;
      continue;
    }
    const char c = text[i];
    if (isControl(c)) return failure("control character " + describeByte(c) + " in contents", i);
    if (c == '\\') {
      if (i + 1 == text.size()) return failure("'\\' at the end of the message escapes nothing", i);
      const char next = text[i + 1];
      if (next != '/' && next != '\\') {
        return failure(std::string("unknown escape '\\") + next + "' (only \\/ and \\\\ exist)", i);
      }
      field += next;
      ++i;
      continue;
    }
    field += c;
  }
  r.ok = true;
  return r;
}

std::string formatMessage(const Message& message, const MessageLimits& limits) {
  if (!isValidName(message.sender)) {
    throw std::invalid_argument("invalid sender name '" + message.sender +
                                "': use letters, digits, '-', '_' and '.'");
  }
  if (!isValidName(message.command)) {
    throw std::invalid_argument("invalid command name '" + message.command +
                                "': use letters, digits, '-', '_' and '.'");
  }
  if (message.fields.size() > limits.max_fields) {
    throw std::invalid_argument("message has " + std::to_string(message.fields.size()) +
                                " fields, more than the limit of " +
                                std::to_string(limits.max_fields));
  }
  for (std::size_t k = 0; k < message.fields.size(); ++k) {
    for (char c : message.fields[k]) {
      if (isControl(c)) {
        throw std::invalid_argument("field " + std::to_string(k + 1) + " holds control character " +
                                    describeByte(c));
      }
    }
  }
  std::string text = message.sender + '/' + message.command;
  if (!message.fields.empty()) text += '/' + joinFields(message.fields);
  if (text.size() > limits.max_bytes) {
    throw std::invalid_argument("message would be " + std::to_string(text.size()) +
                                " bytes, more than the limit of " +
                                std::to_string(limits.max_bytes));
  }
  return text;
}

}  // namespace linework::agents
