// Errors raised on bad user input (files, messages, arguments).
//
// Every error that comes from a file says where: `file:line: message`, or
// `file:line:column: message` when the column is known. Lines and columns count
// from 1; a location of 0 means "unknown" and is left out of the text.
#pragma once

#include <stdexcept>
#include <string>

namespace linework::models {

struct SourceLocation {
  std::string file;  ///< Path as the user gave it; empty for in-memory text.
  int line = 0;      ///< 1-based; 0 when unknown.
  int column = 0;    ///< 1-based; 0 when unknown.

  /// "file:line:column" with the unknown parts left out ("<input>" when file is empty).
  std::string str() const;
};

/// Bad input that a person can fix. what() is "<location>: <message>".
class ParseError : public std::runtime_error {
 public:
  ParseError(SourceLocation where, const std::string& message);

  const SourceLocation& where() const { return where_; }
  /// The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

}  // namespace linework::models
