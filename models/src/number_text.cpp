#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <linework/models/number_text.hpp>

namespace linework::models {

std::string exactText(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string fixedText(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  std::string s = buf;
  if (s.rfind("-0", 0) == 0 && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string significantText(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

double numberOrNaN(const std::string& text) {
  char* end = nullptr;
  const double d = std::strtod(text.c_str(), &end);
  return !text.empty() && end && *end == '\0' ? d : std::nan("");
}

}  // namespace linework::models
