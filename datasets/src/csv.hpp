// Private: the small CSV dialect of the dataset files. Comma-separated, one header
// line, no quoting (no field may contain a comma, a quote or a line break), no
// blank lines; "\r\n" line ends are accepted. Every error names file and line.
#pragma once

#include <string>
#include <vector>

#include <linework/models/errors.hpp>

namespace linework::datasets::csv {

struct Row {
  int line = 0;  ///< 1-based line number in the file.
  std::vector<std::string> fields;
};

struct Table {
  std::string file;
  std::vector<std::string> header;
  std::vector<Row> rows;

  models::SourceLocation at(const Row& row) const { return {file, row.line, 0}; }
};

/// Reads a table; every row must have as many fields as the header.
Table read(const std::string& path);

/// A finite number from a field, or ParseError "<what> '<text>' is not a number".
double number(const Table& table, const Row& row, std::size_t column, const std::string& what);
/// A non-negative integer from a field.
long long integer(const Table& table, const Row& row, std::size_t column, const std::string& what);

/// Throws ParseError at line 1 unless the header equals `expected` (names both).
void expectHeader(const Table& table, const std::vector<std::string>& expected);

/// Shortest text that reads back as the same double.
std::string format(double value);

}  // namespace linework::datasets::csv
