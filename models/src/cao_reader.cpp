// The ViSP .cao reader (format: linework/models/mesh.hpp), with ViSP's load(...)
// includes resolved into one flat model.
#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <linework/models/errors.hpp>
#include <linework/models/mesh.hpp>

namespace linework::models {

namespace fs = std::filesystem;

namespace {

// Token reader over the non-comment lines of a .cao file, keeping line numbers.
class CaoReader {
 public:
  CaoReader(const std::string& text, std::string file) : file_(std::move(file)) {
    std::istringstream in(text);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#') continue;
      lines_.push_back({number, line});
    }
  }

  [[noreturn]] void fail(const std::string& message) const {
    const int line =
        li_ < lines_.size() ? lines_[li_].number : (lines_.empty() ? 0 : lines_.back().number);
    throw ParseError({file_, line, 0}, message);
  }

  bool atEnd() {
    skipSpace();
    return li_ >= lines_.size();
  }

  int line() const { return li_ < lines_.size() ? lines_[li_].number : 0; }

  std::string token(const std::string& what) {
    skipSpace();
    if (li_ >= lines_.size()) fail("unexpected end of file, expected " + what);
    const std::string& s = lines_[li_].text;
    const size_t end = s.find_first_of(" \t", pos_);
    std::string t = s.substr(pos_, end == std::string::npos ? std::string::npos : end - pos_);
    pos_ = end == std::string::npos ? s.size() : end;
    return t;
  }

  double number(const std::string& what) {
    const int at = (skipSpace(), line());
    const std::string t = token(what);
    double v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
      throw ParseError({file_, at, 0}, what + " must be a number, got '" + t + "'");
    }
    return v;
  }

  int count(const std::string& what, int limit) {
    const int at = (skipSpace(), line());
    const std::string t = token(what);
    long long v = -1;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < 0 || v > limit) {
      throw ParseError({file_, at, 0}, what + " must be an integer in [0, " +
                                           std::to_string(limit) + "], got '" + t + "'");
    }
    return static_cast<int>(v);
  }

  int index(const std::string& what, int size) {
    const int at = (skipSpace(), line());
    const int i = count(what, 1 << 30);
    if (i >= size) {
      throw ParseError({file_, at, 0}, what + " " + std::to_string(i) + " is out of range (" +
                                           std::to_string(size) + " defined)");
    }
    return i;
  }

  /// The rest of the current line (after the last token read); moves to the next line.
  /// True when the current line, from the reading position, is a load(...) include.
  bool restIsLoad() {
    skipSpace();
    return li_ < lines_.size() && lines_[li_].text.compare(pos_, 5, "load(") == 0;
  }

  std::string restOfLine() {
    std::string rest;
    if (li_ < lines_.size()) {
      rest = lines_[li_].text.substr(std::min(pos_, lines_[li_].text.size()));
      ++li_;
      pos_ = 0;
    }
    return rest;
  }

 private:
  void skipSpace() {
    while (li_ < lines_.size()) {
      const std::string& s = lines_[li_].text;
      while (pos_ < s.size() && (s[pos_] == ' ' || s[pos_] == '\t')) ++pos_;
      if (pos_ < s.size()) return;
      ++li_;
      pos_ = 0;
    }
  }

  struct Line {
    int number;
    std::string text;
  };
  std::string file_;
  std::vector<Line> lines_;
  size_t li_ = 0;
  size_t pos_ = 0;
};

// The value of name="..." (or name=word) in the parameter text after a record.
std::string caoName(const std::string& rest) {
  const auto p = rest.find("name=");
  if (p == std::string::npos) return "";
  std::string v = rest.substr(p + 5);
  if (!v.empty() && v[0] == '"') {
    const auto q = v.find('"', 1);
    return v.substr(1, q == std::string::npos ? std::string::npos : q - 1);
  }
  return v.substr(0, v.find_first_of(" \t"));
}

/// One load("path", t=[x; y; z], tu=[a; b; c]) line: the part's pose in the including
/// file's frame is T(t) R(tu), tu a rotation vector (rad, or degrees with a "deg" suffix).
struct CaoInclude {
  std::string path;  ///< As written (relative to the including file's folder).
  Eigen::Isometry3d T_file_part = Eigen::Isometry3d::Identity();
  SourceLocation where;
};

/// One file's own primitives and its includes, in file order.
struct CaoFile {
  CaoModel own;
  std::vector<CaoInclude> includes;
};

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

/// The three numbers of "[x; y; z]" (ViSP separates them by ';'); degrees when `angles`
/// allows a "deg" suffix (a "rad" suffix is radians).
Eigen::Vector3d parseTriple(const std::string& text, bool angles, const std::string& what,
                            const SourceLocation& where) {
  std::vector<std::string> values;
  std::stringstream in(text);
  for (std::string v; std::getline(in, v, ';');) values.push_back(trim(v));
  if (values.size() != 3) {
    throw ParseError(where, "load(...): " + what +
                                "=[...] needs 3 numbers separated by ';', got '" + text + "'");
  }
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    std::string v = values[static_cast<size_t>(k)];
    double scale = 1.0;
    if (angles && v.size() > 3 && v.compare(v.size() - 3, 3, "deg") == 0) {
      v = trim(v.substr(0, v.size() - 3));
      scale = M_PI / 180.0;
    } else if (angles && v.size() > 3 && v.compare(v.size() - 3, 3, "rad") == 0) {
      v = trim(v.substr(0, v.size() - 3));
    }
    double x = 0;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
    if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(x)) {
      throw ParseError(where, "load(...): " + what + "=[...] value '" +
                                  values[static_cast<size_t>(k)] + "' is not a number");
    }
    out[k] = x * scale;
  }
  return out;
}

CaoInclude parseLoad(const std::string& line, const SourceLocation& where) {
  CaoInclude inc;
  inc.where = where;
  const std::string text = trim(line);
  const auto close = text.rfind(')');
  if (close == std::string::npos) throw ParseError(where, "load(...) is missing its ')'");
  const std::string inside = text.substr(5, close - 5);
  if (inside.empty() || inside[0] != '"') {
    throw ParseError(where, "load(...) needs a quoted file name, as in load(\"part.cao\")");
  }
  const auto quote = inside.find('"', 1);
  if (quote == std::string::npos) throw ParseError(where, "load(...): unterminated file name");
  inc.path = inside.substr(1, quote - 1);
  if (inc.path.empty()) throw ParseError(where, "load(...): empty file name");
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), tu = Eigen::Vector3d::Zero();
  std::stringstream params(inside.substr(quote + 1));
  for (std::string p; std::getline(params, p, ',');) {
    p = trim(p);
    if (p.empty()) continue;
    const auto open = p.find("=[");
    const auto end = p.rfind(']');
    const std::string key = open == std::string::npos ? p : trim(p.substr(0, open));
    if (open == std::string::npos || end == std::string::npos || end < open ||
        (key != "t" && key != "tu")) {
      throw ParseError(where, "load(...): unknown parameter '" + p +
                                  "', expected t=[x; y; z] (m) or tu=[a; b; c] (rad or deg)");
    }
    const std::string values = p.substr(open + 2, end - open - 2);
    if (key == "t")
      t = parseTriple(values, false, "t", where);
    else
      tu = parseTriple(values, true, "tu", where);
  }
  inc.T_file_part.translation() = t;
  if (tu.norm() > 0)
    inc.T_file_part.linear() = Eigen::AngleAxisd(tu.norm(), tu.normalized()).toRotationMatrix();
  return inc;
}

// One file: its load(...) lines and, unless `includes_only`, its own sections.
CaoFile parseOneFile(const std::string& text, const std::string& name, bool includes_only) {
  CaoReader r(text, name);
  CaoFile file;
  CaoModel& cao = file.own;
  cao.name = fs::path(name).stem().string();
  if (r.atEnd()) r.fail("empty .cao file, expected the header V1");
  const int header_line = r.line();
  const std::string header = r.token("header");
  if (header != "V1" && header != "V2") {
    throw ParseError({name, header_line, 0}, "bad .cao header '" + header + "', expected V1 or V2");
  }
  const bool v2 = header == "V2";
  r.restOfLine();
  const int kLimit = 100000;  // ViSP's own limit per section
  // ViSP reads its load(...) lines right after the header, before the points.
  while (!r.atEnd() && r.restIsLoad()) {
    const int at = r.line();
    file.includes.push_back(parseLoad(r.restOfLine(), {name, at, 0}));
  }
  if (includes_only) return file;
  if (!r.atEnd()) {
    const int at = r.line();
    const std::string peek = r.token("point count");
    long long n = -1;
    const auto res = std::from_chars(peek.data(), peek.data() + peek.size(), n);
    if (res.ec != std::errc() || res.ptr != peek.data() + peek.size() || n < 0 || n > kLimit) {
      throw ParseError({name, at, 0}, "point count must be an integer in [0, " +
                                          std::to_string(kLimit) + "], got '" + peek + "'");
    }
    r.restOfLine();
    for (long long i = 0; i < n; ++i) {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) p[k] = r.number("point coordinate");
      if (v2) {
        r.number("point image coordinate");
        r.number("point image coordinate");
      }
      r.restOfLine();
      cao.points_m.push_back(p);
    }
  } else {
    r.fail("missing the 3D points section");
  }
  const int np = static_cast<int>(cao.points_m.size());
  const int nl = r.count("line count", kLimit);
  r.restOfLine();
  for (int i = 0; i < nl; ++i) {
    CaoModel::Line l;
    l.a = r.index("line point index", np);
    l.b = r.index("line point index", np);
    l.name = caoName(r.restOfLine());
    cao.lines.push_back(l);
  }
  const int nfl = r.count("count of faces from lines", kLimit);
  r.restOfLine();
  for (int i = 0; i < nfl; ++i) {
    CaoModel::Face f;
    const int k = r.count("face line count", kLimit);
    for (int j = 0; j < k; ++j) f.indices.push_back(r.index("face line index", nl));
    f.name = caoName(r.restOfLine());
    cao.faces_from_lines.push_back(std::move(f));
  }
  const int nfp = r.count("count of faces from points", kLimit);
  r.restOfLine();
  for (int i = 0; i < nfp; ++i) {
    CaoModel::Face f;
    const int k = r.count("face point count", kLimit);
    for (int j = 0; j < k; ++j) f.indices.push_back(r.index("face point index", np));
    f.name = caoName(r.restOfLine());
    cao.faces_from_points.push_back(std::move(f));
  }
  // Cylinders and circles are optional at the end of old files, as in ViSP.
  if (r.atEnd()) return file;
  const int nc = r.count("cylinder count", kLimit);
  r.restOfLine();
  for (int i = 0; i < nc; ++i) {
    CaoModel::Cylinder c;
    c.axis_a = r.index("cylinder axis point index", np);
    c.axis_b = r.index("cylinder axis point index", np);
    c.radius_m = r.number("cylinder radius");
    c.name = caoName(r.restOfLine());
    cao.cylinders.push_back(c);
  }
  if (r.atEnd()) return file;
  const int ncirc = r.count("circle count", kLimit);
  r.restOfLine();
  for (int i = 0; i < ncirc; ++i) {
    CaoModel::Circle c;
    c.radius_m = r.number("circle radius");
    c.centre = r.index("circle centre point index", np);
    c.plane_a = r.index("circle plane point index", np);
    c.plane_b = r.index("circle plane point index", np);
    c.name = caoName(r.restOfLine());
    cao.circles.push_back(c);
  }
  if (!r.atEnd()) r.fail("unexpected text after the circles section");
  return file;
}

/// Appends `part` (points mapped by T_into_part) after what `into` holds, its indices
/// shifted past into's points and lines.
void appendCao(CaoModel& into, const CaoModel& part, const Eigen::Isometry3d& T_into_part) {
  const int points = static_cast<int>(into.points_m.size());
  const int lines = static_cast<int>(into.lines.size());
  for (const auto& p : part.points_m) into.points_m.push_back(T_into_part * p);
  for (auto l : part.lines) {
    l.a += points;
    l.b += points;
    into.lines.push_back(l);
  }
  for (auto f : part.faces_from_lines) {
    for (int& i : f.indices) i += lines;
    into.faces_from_lines.push_back(f);
  }
  for (auto f : part.faces_from_points) {
    for (int& i : f.indices) i += points;
    into.faces_from_points.push_back(f);
  }
  for (auto c : part.cylinders) {
    c.axis_a += points;
    c.axis_b += points;
    into.cylinders.push_back(c);
  }
  for (auto c : part.circles) {
    c.centre += points;
    c.plane_a += points;
    c.plane_b += points;
    into.circles.push_back(c);
  }
}

std::string readText(const std::string& path, const SourceLocation& where, const std::string& why) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(where, why);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Resolves includes depth first, as ViSP's vpMbTracker::loadCAOModel does: a file's
/// includes come before its own primitives, and a file already loaded anywhere in the
/// model is not loaded again (ViSP skips it; its own words call that a "cyclic
/// dependency"). An include of a file that is still being read (a true cycle) is an
/// error here, where ViSP only warns.
class CaoFlattener {
 public:
  void add(const std::string& text, const std::string& name, const Eigen::Isometry3d& T_model_file,
           CaoModel& model) {
    const fs::path self = fs::weakly_canonical(fs::absolute(name));
    // The includes first (ViSP loads them as it reads them), so that an include's error
    // is reported before one later in this file.
    const std::vector<CaoInclude> includes = parseOneFile(text, name, true).includes;
    reading_.push_back({self, name});
    loaded_.insert(self);
    for (const CaoInclude& inc : includes) {
      const fs::path written(inc.path);
      const std::string shown =
          written.is_absolute() ? inc.path : (fs::path(name).parent_path() / written).string();
      const fs::path resolved =
          fs::weakly_canonical(written.is_absolute() ? written : self.parent_path() / written);
      for (const auto& [path, as_named] : reading_) {
        if (path == resolved)
          throw ParseError(inc.where,
                           "load(\"" + inc.path + "\") is an include cycle: " + chain(as_named));
      }
      if (loaded_.count(resolved)) continue;  // loaded once, as ViSP does
      const std::string part_text =
          readText(resolved.string(), inc.where, "cannot open the included file '" + shown + "'");
      add(part_text, shown, T_model_file * inc.T_file_part, model);
    }
    appendCao(model, parseOneFile(text, name, false).own, T_model_file);
    reading_.pop_back();
  }

 private:
  // "a.cao -> b.cao -> a.cao" from the file `start` (being read) to the current one and back.
  std::string chain(const std::string& start) const {
    std::string text;
    bool on = false;
    for (const auto& [path, as_named] : reading_) {
      on = on || as_named == start;
      if (on) text += as_named + " -> ";
    }
    return text + start;
  }

  std::vector<std::pair<fs::path, std::string>> reading_;
  std::set<fs::path> loaded_;
};

}  // namespace

CaoModel parseCao(const std::string& text, const std::string& name) {
  CaoModel model;
  CaoFlattener().add(text, name, Eigen::Isometry3d::Identity(), model);
  model.name = fs::path(name).stem().string();
  return model;
}

CaoModel readCao(const std::string& path) {
  return parseCao(readText(path, {path, 0, 0}, "cannot open file"), path);
}

}  // namespace linework::models
