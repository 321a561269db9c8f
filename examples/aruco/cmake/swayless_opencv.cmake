# Locates the OpenCV modules the adapters need and defines the INTERFACE target
# swayless_example_opencv (empty if not found) plus SWAYLESS_EXAMPLE_OPENCV_FOUND.
#
# First tries OpenCV's own package config (libopencv-dev). Debian can ship the
# module packages (libopencv-core-dev, libopencv-contrib-dev, ...) without it, so
# the fallback looks for <opencv2/aruco.hpp> and the libopencv_<module> libraries
# directly. Included from examples/aruco and examples/realsense; idempotent.
if(TARGET swayless_example_opencv)
  return()
endif()

set(_swl_cv_modules core imgproc calib3d aruco imgcodecs)
set(SWAYLESS_EXAMPLE_OPENCV_FOUND OFF)
add_library(swayless_example_opencv INTERFACE)

find_package(OpenCV QUIET COMPONENTS ${_swl_cv_modules})
if(OpenCV_FOUND)
  target_include_directories(swayless_example_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(swayless_example_opencv INTERFACE ${OpenCV_LIBS})
  set(SWAYLESS_EXAMPLE_OPENCV_FOUND ON)
  set(_swl_cv_how "OpenCV ${OpenCV_VERSION} package config")
else()
  find_path(SWAYLESS_OPENCV_INCLUDE_DIR opencv2/aruco.hpp PATH_SUFFIXES opencv4)
  set(_swl_cv_libs)
  set(_swl_cv_ok ${SWAYLESS_OPENCV_INCLUDE_DIR})
  foreach(m ${_swl_cv_modules})
    find_library(SWAYLESS_OPENCV_${m}_LIBRARY NAMES opencv_${m})
    if(SWAYLESS_OPENCV_${m}_LIBRARY)
      list(APPEND _swl_cv_libs ${SWAYLESS_OPENCV_${m}_LIBRARY})
    else()
      set(_swl_cv_ok OFF)
    endif()
  endforeach()
  if(_swl_cv_ok)
    target_include_directories(swayless_example_opencv SYSTEM INTERFACE ${SWAYLESS_OPENCV_INCLUDE_DIR})
    target_link_libraries(swayless_example_opencv INTERFACE ${_swl_cv_libs})
    set(SWAYLESS_EXAMPLE_OPENCV_FOUND ON)
    set(_swl_cv_how "headers in ${SWAYLESS_OPENCV_INCLUDE_DIR} and libopencv_{${_swl_cv_modules}}")
  endif()
endif()

if(SWAYLESS_EXAMPLE_OPENCV_FOUND)
  message(STATUS "swayless examples: OpenCV found (${_swl_cv_how})")
else()
  message(STATUS "swayless examples: OpenCV (core imgproc calib3d aruco imgcodecs) not found; "
                 "skipping the OpenCV parts of examples/aruco and examples/realsense")
endif()
# The cache of the including scope needs the flag too.
set(SWAYLESS_EXAMPLE_OPENCV_FOUND ${SWAYLESS_EXAMPLE_OPENCV_FOUND} CACHE INTERNAL "OpenCV usable by the examples")
