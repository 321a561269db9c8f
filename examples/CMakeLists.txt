# Examples: the only place that touches CLI parsing, JSON, OpenCV, librealsense or serial ports.

# examples/common: what the example programs share (the shaper's CLI options,
# common/shaper_options.hpp), included as "common/…".
find_package(CLI11 CONFIG QUIET)
if(TARGET CLI11::CLI11)
  add_library(swayless_example_cli INTERFACE)
  target_include_directories(swayless_example_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(swayless_example_cli INTERFACE swayless::swayless CLI11::CLI11)
endif()

add_subdirectory(crane_driver)
add_subdirectory(accuracy)
add_subdirectory(reliability)
add_subdirectory(identify)
foreach(dir aruco realsense stepper mcu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
