// Numbers as text, one way across Linework: reports and messages use these.
#pragma once

#include <string>

namespace linework::models {

/// Round-trips a double: 17 significant digits ("%.17g"); "nan", "inf", "-inf" as printf.
std::string exactText(double v);

/// `digits` decimals ("%.*f"); "nan" for any non-finite value; a negative zero after
/// rounding ("-0.000") is written without its sign.
std::string fixedText(double v, int digits = 3);

/// `digits` significant digits ("%.*g", e.g. 0.8806 or 1.234e+04 for 4); "nan", "inf",
/// "-inf" as printf.
std::string significantText(double v, int digits = 4);

/// The whole of `text` as a number (strtod's syntax); NaN when it is empty, not a number
/// or has anything after the number.
double numberOrNaN(const std::string& text);

}  // namespace linework::models
