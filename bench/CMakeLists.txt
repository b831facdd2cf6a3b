# Benchmarks print figures; they never fail on time. See README "Benchmarks".
