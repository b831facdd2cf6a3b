#include "csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>

namespace linework::datasets::csv {

namespace {
std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',')
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}
}  // namespace

Table read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw models::ParseError({path, 0, 0}, "cannot open file");
  Table t;
  t.file = path;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) throw models::ParseError({path, n, 0}, "blank line");
    if (line.find('"') != std::string::npos) {
      throw models::ParseError({path, n, 0}, "quotes are not part of this CSV dialect");
    }
    if (n == 1) {
      t.header = split(line);
      continue;
    }
    Row row{n, split(line)};
    if (row.fields.size() != t.header.size()) {
      throw models::ParseError({path, n, 0}, std::to_string(row.fields.size()) +
                                                 " fields, the header has " +
                                                 std::to_string(t.header.size()));
    }
    t.rows.push_back(std::move(row));
  }
  if (n == 0) throw models::ParseError({path, 0, 0}, "empty file (no header line)");
  return t;
}

double number(const Table& table, const Row& row, std::size_t column, const std::string& what) {
  const std::string& s = row.fields.at(column);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
    throw models::ParseError(table.at(row), what + " '" + s + "' is not a finite number");
  }
  return v;
}

long long integer(const Table& table, const Row& row, std::size_t column, const std::string& what) {
  const std::string& s = row.fields.at(column);
  long long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < 0) {
    throw models::ParseError(table.at(row), what + " '" + s + "' is not a non-negative integer");
  }
  return v;
}

void expectHeader(const Table& table, const std::vector<std::string>& expected) {
  if (table.header != expected) {
    throw models::ParseError({table.file, 1, 0}, "header is '" + joined(table.header) +
                                                     "', expected '" + joined(expected) + "'");
  }
}

std::string format(double value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

}  // namespace linework::datasets::csv
