cmake_minimum_required(VERSION 3.16)
project(swayless VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Real-time identification and reference shaping for suspended payloads")

# Options default on only when swayless is the top-level project.
set(_swayless_top OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_swayless_top ON)
endif()
# An optimised build unless told otherwise (tests run Monte Carlo studies).
if(_swayless_top AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
option(SWAYLESS_BUILD_TESTS "Build the Catch2 tests" ${_swayless_top})
option(SWAYLESS_BUILD_BENCHMARKS "Build the Google Benchmark benchmarks" ${_swayless_top})
option(SWAYLESS_BUILD_EXAMPLES "Build the examples (crane driver, adapters)" ${_swayless_top})
option(SWAYLESS_BUILD_PYTHON "Build the pybind11 Python module" ${_swayless_top})
option(SWAYLESS_WERROR "Treat warnings as errors in swayless's own targets" OFF)
option(SWAYLESS_SANITIZE "Build swayless's own targets with AddressSanitizer + UBSan" OFF)
option(SWAYLESS_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(SWAYLESS_UNITY_BUILD "Compile swayless_tests, the Python module and crane_driver in unity groups (a full build in less CPU time)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(GNUInstallDirs)

add_library(swayless INTERFACE)
add_library(swayless::swayless ALIAS swayless)
target_compile_features(swayless INTERFACE cxx_std_17)
target_include_directories(swayless INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swayless INTERFACE Eigen3::Eigen)

# Warning flags for the project's own executables (not forced on consumers).
add_library(swayless_warnings INTERFACE)
target_compile_options(swayless_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${SWAYLESS_WERROR}>:-Werror>)
include(cmake/SwaylessSanitize.cmake)
include(cmake/SwaylessFuzz.cmake)  # swayless_add_fuzzer()

# ---- install + package config ------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS swayless EXPORT swaylessTargets)
install(DIRECTORY include/swayless DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(SWAYLESS_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/swayless)
install(EXPORT swaylessTargets NAMESPACE swayless:: DESTINATION ${SWAYLESS_CMAKE_DIR})
configure_package_config_file(cmake/swaylessConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/swaylessConfig.cmake INSTALL_DESTINATION ${SWAYLESS_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/swaylessConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/swaylessConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/swaylessConfigVersion.cmake
        DESTINATION ${SWAYLESS_CMAKE_DIR})
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/swayless)

# ---- subprojects ---------------------------------------------------------------
if(SWAYLESS_BUILD_TESTS OR SWAYLESS_BUILD_EXAMPLES OR SWAYLESS_BUILD_PYTHON)
  enable_testing()
endif()
if(SWAYLESS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SWAYLESS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SWAYLESS_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()
if(SWAYLESS_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
include(cmake/SwaylessValgrind.cmake)  # valgrind_crane_driver test
