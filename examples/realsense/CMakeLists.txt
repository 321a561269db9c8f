# examples/realsense: the D435i's left IR stream as timestamped cv::Mat frames.
#  - ir_stream.hpp (no SDK, no OpenCV): config with the rig's defaults, intrinsics,
#    FrameClock (ms stamps → s since the first frame); always built and tested.
#  - ir_camera.hpp/.cpp: needs librealsense2 (not in Debian) and OpenCV; built only
#    where find_package(realsense2) succeeds.
find_package(Catch2 2 QUIET)

add_library(swayless_realsense_core INTERFACE)
target_include_directories(swayless_realsense_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_features(swayless_realsense_core INTERFACE cxx_std_17)

if(TARGET Catch2::Catch2)
  if(NOT TARGET swayless_example_catch_main)
    add_library(swayless_example_catch_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/../aruco/catch_main.cpp)
    target_link_libraries(swayless_example_catch_main PUBLIC Catch2::Catch2)
  endif()
  add_executable(example_realsense_stream_tests test_ir_stream.cpp)
  target_link_libraries(example_realsense_stream_tests PRIVATE swayless_realsense_core swayless_warnings
                        swayless_example_catch_main)
  add_test(NAME example_realsense_stream COMMAND example_realsense_stream_tests)
else()
  message(STATUS "examples/realsense: Catch2 v2 not found; skipping its unit tests")
endif()

find_package(realsense2 QUIET)
include(${CMAKE_CURRENT_SOURCE_DIR}/../aruco/cmake/swayless_opencv.cmake)
if(NOT realsense2_FOUND)
  message(STATUS "examples/realsense: librealsense2 not found; skipping RealSenseIrCamera (the SDK-free parts are tested)")
  return()
endif()
if(NOT SWAYLESS_EXAMPLE_OPENCV_FOUND)
  message(STATUS "examples/realsense: OpenCV not found; skipping RealSenseIrCamera")
  return()
endif()
add_library(swayless_realsense STATIC ir_camera.cpp)
target_link_libraries(swayless_realsense PUBLIC swayless_realsense_core swayless_example_opencv realsense2::realsense2
                      PRIVATE swayless_warnings)
