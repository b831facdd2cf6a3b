// The text of the exception a call throws, for tests that assert exact error messages.
#pragma once

#include <exception>
#include <string>

namespace linework::testing {

/// what() of the std::exception that f() throws; "" when it throws nothing.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace linework::testing
