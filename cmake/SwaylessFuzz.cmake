# Fuzz targets: libFuzzer binaries (SWAYLESS_FUZZERS=ON, clang only) and, with any
# compiler, a replay of each committed corpus as a ctest.
#
#   swayless_add_fuzzer(<name> [SOURCES] <source>... [LIBS <lib>...] [INCLUDES <dir>...] CORPUS <dir>)
#
# <source>... defines extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t).
# Always: an executable <name>_replay (the sources + tests/fuzz/replay_main.cpp)
# and the ctest fuzz_regressions_<name>, which runs every file in <dir> (relative
# to the calling CMakeLists.txt) through LLVMFuzzerTestOneInput; an abort fails it.
# With SWAYLESS_FUZZERS=ON also the libFuzzer binary <name>, built with
# SWAYLESS_FUZZ_FLAGS into <build>/fuzzers/ and listed in
# <build>/fuzzers/fuzzers.txt (name TAB corpus; scripts/fuzz reads it).
# Both link swayless::swayless, swayless_warnings and <lib>... and get the
# include directories <dir>...; code in LIBS is not coverage-instrumented for
# libFuzzer (put the code to explore in SOURCES or in headers).

set(SWAYLESS_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(SWAYLESS_FUZZ_LIST ${CMAKE_BINARY_DIR}/fuzzers/fuzzers.txt)
set(_swayless_fuzz_replay_main ${CMAKE_CURRENT_LIST_DIR}/../tests/fuzz/replay_main.cpp)

if(SWAYLESS_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SWAYLESS_FUZZERS=ON needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}; "
                        "configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer,address,undefined)
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }]]
    SWAYLESS_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT SWAYLESS_HAVE_LIBFUZZER)
    message(FATAL_ERROR "SWAYLESS_FUZZERS=ON: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer "
                        "(on Debian: apt-get install libclang-rt-14-dev)")
  endif()
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzzers)
  file(WRITE ${SWAYLESS_FUZZ_LIST} "")
endif()

function(swayless_add_fuzzer name)
  set(args ${ARGN})
  if(name STREQUAL "NAME")  # also accept swayless_add_fuzzer(NAME <name> ...)
    list(POP_FRONT args name)
  endif()
  cmake_parse_arguments(ARG "" "CORPUS" "SOURCES;LIBS;INCLUDES" ${args})
  set(sources ${ARG_SOURCES} ${ARG_UNPARSED_ARGUMENTS})
  if(NOT sources)
    message(FATAL_ERROR "swayless_add_fuzzer(${name}): no sources")
  endif()
  if(NOT ARG_CORPUS)
    message(FATAL_ERROR "swayless_add_fuzzer(${name}): CORPUS <dir> is required")
  endif()
  get_filename_component(corpus "${ARG_CORPUS}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT IS_DIRECTORY "${corpus}")
    message(FATAL_ERROR "swayless_add_fuzzer(${name}): corpus directory ${corpus} does not exist")
  endif()

  if(NOT TARGET swayless_fuzz_replay_main)
    add_library(swayless_fuzz_replay_main OBJECT ${_swayless_fuzz_replay_main})
    target_compile_features(swayless_fuzz_replay_main PRIVATE cxx_std_17)
    target_link_libraries(swayless_fuzz_replay_main PRIVATE swayless_warnings)
  endif()
  add_executable(${name}_replay ${sources})
  target_link_libraries(${name}_replay PRIVATE swayless_fuzz_replay_main swayless::swayless swayless_warnings
                                               ${ARG_LIBS})
  target_include_directories(${name}_replay PRIVATE ${ARG_INCLUDES})
  add_test(NAME fuzz_regressions_${name} COMMAND ${name}_replay "${corpus}")

  if(SWAYLESS_FUZZERS)
    add_executable(${name} ${sources})
    target_link_libraries(${name} PRIVATE swayless::swayless swayless_warnings ${ARG_LIBS})
    target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
    target_compile_options(${name} PRIVATE ${SWAYLESS_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE ${SWAYLESS_FUZZ_FLAGS})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzzers)
    file(APPEND ${SWAYLESS_FUZZ_LIST} "${name}\t${corpus}\n")
  endif()
endfunction()
