find_package(Catch2 2 REQUIRED)

add_executable(swayless_tests
  main.cpp alloc_counter.cpp test_integrals.cpp test_estimator.cpp test_tdf.cpp test_profile.cpp
  test_shaper.cpp test_plant_analysis.cpp test_spectrum.cpp test_maneuver.cpp test_refined.cpp test_reliability.cpp
  test_identify.cpp test_rig.cpp test_shaper_rig.cpp test_shaper_factory.cpp test_second_mode.cpp)
target_link_libraries(swayless_tests PRIVATE swayless::swayless swayless_warnings Catch2::Catch2)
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

# Fuzz targets: their committed corpora are replayed as ctests with any compiler
# (libFuzzer binaries with SWAYLESS_FUZZERS=ON; see cmake/SwaylessFuzz.cmake, scripts/fuzz).
add_subdirectory(fuzz)
