find_package(Catch2 2 REQUIRED)

add_executable(swayless_tests
  main.cpp alloc_counter.cpp test_integrals.cpp test_estimator.cpp test_tdf.cpp test_profile.cpp
  test_shaper.cpp test_plant_analysis.cpp test_spectrum.cpp test_maneuver.cpp test_refined.cpp test_reliability.cpp
  test_identify.cpp test_rig.cpp test_shaper_rig.cpp test_shaper_factory.cpp test_second_mode.cpp
  test_old_include_paths.cpp test_default_rigs.cpp test_latency.cpp test_transient.cpp
  test_whiteness.cpp test_robust_shapers.cpp)
target_link_libraries(swayless_tests PRIVATE swayless::swayless swayless_warnings Catch2::Catch2)
# Unity groups: the test files that share most of their Eigen instantiations compiled
# together (a full build of swayless_tests in about 35 % less CPU time; the groups avoid
# the files whose file-local names collide). SWAYLESS_UNITY_BUILD=OFF compiles every file
# on its own.
if(SWAYLESS_UNITY_BUILD AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.18)  # GROUP mode: 3.18
  set_target_properties(swayless_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(test_shaper_rig.cpp test_second_mode.cpp PROPERTIES UNITY_GROUP rig_shaping)
  set_source_files_properties(test_reliability.cpp test_shaper.cpp test_estimator.cpp PROPERTIES UNITY_GROUP shaper)
  set_source_files_properties(test_refined.cpp test_identify.cpp test_tdf.cpp test_latency.cpp test_transient.cpp
                              PROPERTIES UNITY_GROUP identify)
  set_source_files_properties(test_shaper_factory.cpp test_maneuver.cpp test_rig.cpp PROPERTIES UNITY_GROUP maneuver)
  set_source_files_properties(test_plant_analysis.cpp test_spectrum.cpp test_profile.cpp test_integrals.cpp
                              test_robust_shapers.cpp PROPERTIES UNITY_GROUP analysis)
endif()
add_test(NAME cpp_unit_tests COMMAND swayless_tests --order rand --rng-seed 1)

# The installed package, consumed by a separate project (find_package(swayless CONFIG)).
add_test(NAME cpp_install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_install_test.cmake)

# Every ```cpp block of the docs, compiled (warnings as errors) and run; the include
# rules of docs/architecture.md (tests/docs/; the ```python blocks: python/CMakeLists.txt).
add_test(NAME doc_snippets_cpp
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/doc_snippets
    -DCXX=${CMAKE_CXX_COMPILER} "-DINCLUDES=$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_cpp_snippets.cmake)
add_test(NAME doc_architecture_rules
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_architecture.cmake)
add_test(NAME doc_architecture_rules_catch
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/architecture_cases
    -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_architecture_catches.cmake)

# Fuzz targets: their committed corpora are replayed as ctests with any compiler
# (libFuzzer binaries with SWAYLESS_FUZZERS=ON; see cmake/SwaylessFuzz.cmake, scripts/fuzz).
add_subdirectory(fuzz)
