# Examples: the only place that touches CLI parsing, JSON, OpenCV, librealsense or serial ports.
add_subdirectory(crane_driver)
add_subdirectory(accuracy)
add_subdirectory(reliability)
foreach(dir aruco realsense stepper)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
