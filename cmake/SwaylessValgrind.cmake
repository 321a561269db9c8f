# The example crane driver's default job under valgrind memcheck (when valgrind
# is installed): any memory error or leak fails the test. Not in a sanitizer
# build (valgrind cannot run AddressSanitizer binaries).
if(NOT TARGET crane_driver OR SWAYLESS_SANITIZE)
  return()
endif()
find_program(SWAYLESS_VALGRIND valgrind)
if(NOT SWAYLESS_VALGRIND)
  message(STATUS "swayless: valgrind not found; skipping the valgrind_crane_driver test")
  return()
endif()
add_test(NAME valgrind_crane_driver
  COMMAND ${SWAYLESS_VALGRIND} --tool=memcheck --error-exitcode=1 --leak-check=full
          $<TARGET_FILE:crane_driver> --json)
set_tests_properties(valgrind_crane_driver PROPERTIES TIMEOUT 600)
