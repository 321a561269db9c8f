# SWAYLESS_SANITIZE=ON: build swayless's own targets (everything that links
# swayless_warnings: tests, examples, benchmarks, fuzz replays) with
# AddressSanitizer + UndefinedBehaviorSanitizer; any report aborts the program.
# Consumers of the installed package are not affected.
if(NOT SWAYLESS_SANITIZE)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  message(FATAL_ERROR "SWAYLESS_SANITIZE=ON needs GCC or Clang (got ${CMAKE_CXX_COMPILER_ID})")
endif()
if(SWAYLESS_BUILD_PYTHON)
  message(FATAL_ERROR "SWAYLESS_SANITIZE=ON needs SWAYLESS_BUILD_PYTHON=OFF: "
                      "a sanitized extension module cannot be loaded into an unsanitized Python")
endif()
set(SWAYLESS_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
target_compile_options(swayless_warnings INTERFACE ${SWAYLESS_SANITIZE_FLAGS})
target_link_options(swayless_warnings INTERFACE ${SWAYLESS_SANITIZE_FLAGS})
message(STATUS "swayless: sanitizers on (${SWAYLESS_SANITIZE_FLAGS})")
