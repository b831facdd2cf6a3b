// Seeded property tests: the number of trials and the seed can be set from the
// environment (LINEWORK_TRIALS, LINEWORK_SEED) so a failure can be replayed and
// a longer run made without recompiling.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>

namespace linework::testing {

/// LINEWORK_TRIALS if set (> 0), else `fallback`.
inline int trials(int fallback) {
  if (const char* s = std::getenv("LINEWORK_TRIALS")) {
    const int n = std::atoi(s);
    if (n > 0) return n;
  }
  return fallback;
}

/// LINEWORK_SEED if set, else `fallback`. Print it in failure messages.
inline std::uint64_t seed(std::uint64_t fallback = 20261213) {
  if (const char* s = std::getenv("LINEWORK_SEED")) return std::strtoull(s, nullptr, 10);
  return fallback;
}

inline std::mt19937_64 rng(std::uint64_t fallback = 20261213) {
  return std::mt19937_64(seed(fallback));
}

/// " (LINEWORK_SEED=<seed>)": append to a failure message so the run can be replayed.
inline std::string replay() { return " (LINEWORK_SEED=" + std::to_string(seed()) + ")"; }

/// A uniform draw in [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace linework::testing
