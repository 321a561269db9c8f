# libFuzzer targets (scripts/fuzz) whose seed/regression corpora are replayed by ctest.
swayless_add_fuzzer(fuzz_shaper fuzz_shaper.cpp CORPUS corpus/fuzz_shaper)
swayless_add_fuzzer(fuzz_estimators fuzz_estimators.cpp CORPUS corpus/fuzz_estimators)
