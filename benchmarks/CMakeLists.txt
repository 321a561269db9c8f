# Benchmarks of swayless (issue 4). Built with the project when
# SWAYLESS_BUILD_BENCHMARKS is on; scripts/bench builds and runs them in Release.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(WARNING "swayless: Google Benchmark not found (apt-get install libbenchmark-dev); benchmarks skipped")
  return()
endif()

# Google Benchmark suite: the library, the baselines, the growth check.
add_executable(swayless_bench swayless_bench.cpp)
target_link_libraries(swayless_bench PRIVATE swayless::swayless swayless_warnings benchmark::benchmark)

# Latency distribution of single calls (p50 / p99 / p99.9 / max), plain steady_clock.
add_executable(swayless_jitter jitter.cpp)
target_link_libraries(swayless_jitter PRIVATE swayless::swayless swayless_warnings)

# One cheap smoke test: both binaries run (tiny min time, small count). It checks
# that they run and that the shaper completes its maneuvers; it never asserts times.
add_test(NAME bench_smoke
         COMMAND ${CMAKE_COMMAND}
                 -DBENCH=$<TARGET_FILE:swayless_bench>
                 -DJITTER=$<TARGET_FILE:swayless_jitter>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/smoke.cmake)
set_tests_properties(bench_smoke PROPERTIES TIMEOUT 120 LABELS benchmark)
