# examples/aruco: camera frame → marker position in mm relative to the trolley.
#  - pinhole.hpp (no OpenCV): pixels → mm, absolute payload position; always built and tested.
#  - marker_tracker.hpp, synthetic_frames.hpp, aruco_replay: need OpenCV (core imgproc calib3d aruco imgcodecs).
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/swayless_opencv.cmake)
find_package(Catch2 2 QUIET)

add_library(swayless_aruco_geometry INTERFACE)
target_include_directories(swayless_aruco_geometry INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_features(swayless_aruco_geometry INTERFACE cxx_std_17)

if(TARGET Catch2::Catch2 AND NOT TARGET swayless_example_catch_main)
  add_library(swayless_example_catch_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/catch_main.cpp)
  target_link_libraries(swayless_example_catch_main PUBLIC Catch2::Catch2)
endif()

if(TARGET Catch2::Catch2)
  add_executable(example_aruco_pinhole_tests test_pinhole.cpp)
  target_link_libraries(example_aruco_pinhole_tests PRIVATE swayless_aruco_geometry swayless::swayless
                        swayless_warnings swayless_example_catch_main)
  add_test(NAME example_aruco_pinhole COMMAND example_aruco_pinhole_tests)
else()
  message(STATUS "examples/aruco: Catch2 v2 not found; skipping its unit tests")
endif()

if(NOT SWAYLESS_EXAMPLE_OPENCV_FOUND)
  message(STATUS "examples/aruco: OpenCV not found; skipping MarkerTracker and aruco_replay")
  return()
endif()

add_library(swayless_aruco INTERFACE)
target_link_libraries(swayless_aruco INTERFACE swayless_aruco_geometry swayless_example_opencv swayless::swayless)

if(TARGET Catch2::Catch2)
  add_executable(example_aruco_tracker_tests test_marker_tracker.cpp)
  target_link_libraries(example_aruco_tracker_tests PRIVATE swayless_aruco swayless_warnings
                        swayless_example_catch_main)
  add_test(NAME example_aruco_tracker COMMAND example_aruco_tracker_tests)
  # The independent renderer (camera_sim.hpp) against the exact pixel-area integral,
  # and the tracker on its frames: pixel locking, lens distortion, refinement statuses.
  add_executable(example_aruco_camera_sim_tests test_camera_sim.cpp)
  target_link_libraries(example_aruco_camera_sim_tests PRIVATE swayless_aruco swayless_warnings
                        swayless_example_catch_main)
  add_test(NAME example_aruco_camera_sim COMMAND example_aruco_camera_sim_tests)
endif()

# Pixel-locking curve (error against sub-pixel phase, corners vs refined) as CSV, for
# scripts/plot_pixel_locking.py.
add_executable(aruco_pixel_locking pixel_locking.cpp)
target_link_libraries(aruco_pixel_locking PRIVATE swayless_aruco swayless_warnings)

# Per-frame cost: detection + tracking of one 848×100 frame (Google Benchmark).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(aruco_frame_bench aruco_frame_bench.cpp)
  target_link_libraries(aruco_frame_bench PRIVATE swayless_aruco swayless_warnings benchmark::benchmark)
endif()

find_package(CLI11 CONFIG QUIET)
if(TARGET CLI11::CLI11)
  add_executable(aruco_replay aruco_replay.cpp)
  target_link_libraries(aruco_replay PRIVATE swayless_aruco swayless_example_cli swayless_warnings)
  # Synthetic 300 Hz sequence of the rig (ωn = 4.273 rad/s) with pixel quantization and noise:
  # the identified ωn must be within 2 %.
  add_test(NAME example_aruco_replay COMMAND aruco_replay --expect-wn 4.273 --tolerance 0.02)
  # The same through files: save a sequence, then replay it from disk.
  set(_replay_dir ${CMAKE_CURRENT_BINARY_DIR}/replay_sequence)
  add_test(NAME example_aruco_replay_files
    COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:aruco_replay> -DDIR=${_replay_dir}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_replay_files.cmake)
  # Frames from the independent renderer (aruco_render), replayed as a new user would
  # (--window 0.35,0.6 --estimate-zeta): the issue-9 targets on the tracker's rms
  # error and on ω̂ through the camera path (ωn = 4.273 rad/s, ζ = 0.01).
  add_executable(aruco_render aruco_render.cpp)
  target_link_libraries(aruco_render PRIVATE swayless_aruco swayless_example_cli swayless_warnings)
  foreach(_case "clean|0.002|" "camera_like|0.005|--camera-like" "distorted|0.002|--k1=-0.08"
          "distorted_camera_like|0.005|--camera-like --k1=-0.08")
    string(REPLACE "|" ";" _parts "${_case}")
    list(GET _parts 0 _name)
    list(GET _parts 1 _tol)
    list(GET _parts 2 _flags)
    add_test(NAME example_aruco_independent_${_name}
      COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:aruco_render> -DREPLAY=$<TARGET_FILE:aruco_replay>
              -DDIR=${CMAKE_CURRENT_BINARY_DIR}/independent_${_name} "-DFLAGS=${_flags}" -DTOL=${_tol}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/run_independent.cmake)
  endforeach()
  # The same targets with the corner centre alone (--refinement none) must fail:
  # the check can tell the two trackers apart.
  add_test(NAME example_aruco_independent_corners_fail
    COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:aruco_render> -DREPLAY=$<TARGET_FILE:aruco_replay>
            -DDIR=${CMAKE_CURRENT_BINARY_DIR}/independent_corners -DFLAGS= -DTOL=0.002 "-DEXTRA=--refinement=none"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_independent.cmake)
  set_tests_properties(example_aruco_independent_corners_fail PROPERTIES WILL_FAIL TRUE)
  # Motion blur and the camera path's zero (blur_study.py, plain python3): the frame at the
  # step, exposed across it, is off the rest by K·v_max·exposure/8; a pre-roll's zero or the
  # library's defaults remove the bias; the issue's camera targets on 3 ms-exposure frames.
  add_test(NAME example_aruco_bad_arguments
    COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:aruco_render> -DREPLAY=$<TARGET_FILE:aruco_replay>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/bad_arguments -P ${CMAKE_CURRENT_SOURCE_DIR}/bad_arguments.cmake)
  set_tests_properties(example_aruco_bad_arguments PROPERTIES TIMEOUT 60)
  find_program(_aruco_study_python NAMES python3)
  if(_aruco_study_python)
    add_test(NAME example_aruco_blur_study
      COMMAND ${_aruco_study_python} ${CMAKE_CURRENT_SOURCE_DIR}/blur_study.py --render $<TARGET_FILE:aruco_render>
              --replay $<TARGET_FILE:aruco_replay> --seeds 3 --exposures 0,3 --pre-roll 0.1 --quick --work ${CMAKE_CURRENT_BINARY_DIR}/blur_study
              --check)
    set_tests_properties(example_aruco_blur_study PROPERTIES TIMEOUT 300)
  endif()
else()
  message(STATUS "examples/aruco: CLI11 not found; skipping aruco_replay")
endif()
