# pybind11 bindings of swayless: builds the extension _swayless into
# <build>/python/swayless/ next to a copy of the pure-Python package, so that
# PYTHONPATH=<build>/python makes `import swayless` work from the build tree.

# An interpreter that has numpy: /usr/bin/python3 on Debian, unless told otherwise.
if(NOT DEFINED Python_EXECUTABLE AND DEFINED PYTHON_EXECUTABLE)
  set(Python_EXECUTABLE "${PYTHON_EXECUTABLE}")
endif()
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.7 REQUIRED COMPONENTS Interpreter Development.Module)

# pybind11's CMake package: Debian's (/usr/lib/cmake/pybind11), or the one that
# ships with the pip package of the chosen interpreter.
if(NOT pybind11_DIR)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
                  OUTPUT_VARIABLE _swayless_pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _swayless_pybind11_rc ERROR_QUIET)
  if(_swayless_pybind11_rc EQUAL 0 AND EXISTS "${_swayless_pybind11_dir}")
    list(APPEND CMAKE_PREFIX_PATH "${_swayless_pybind11_dir}")
  endif()
endif()
find_package(pybind11 2.6 CONFIG REQUIRED)

set(SWAYLESS_PYTHON_PACKAGE_DIR "${CMAKE_CURRENT_BINARY_DIR}/swayless")

pybind11_add_module(_swayless
  src/module.cpp
  src/bind_integrals.cpp
  src/bind_algebraic_estimator.cpp
  src/bind_tdf.cpp
  src/bind_profile.cpp
  src/bind_robust_shapers.cpp
  src/bind_ramped_profile.cpp
  src/bind_stepper_schedule.cpp
  src/bind_refined_estimator.cpp
  src/bind_step_response.cpp
  src/bind_cramer_rao.cpp
  src/bind_shaper_config.cpp
  src/bind_shaper_status.cpp
  src/bind_lock_info.cpp
  src/bind_real_time_shaper.cpp
  src/bind_plant.cpp
  src/bind_maneuver.cpp
  src/bind_analysis.cpp
  src/bind_spectrum.cpp
  src/bind_identify.cpp)
target_link_libraries(_swayless PRIVATE swayless::swayless swayless_warnings)
# Two unity groups (the bindings share most of their pybind11 and Eigen instantiations):
# about 60 % less CPU time for the module than one file at a time. bind_a: the algebraic
# estimator, the designers, the shaper and the simulation; bind_b: the lock-time fits
# (RefinedEstimator, identify()) with their models and bounds, and the module. A file in
# no group compiles on its own; SWAYLESS_UNITY_BUILD=OFF compiles every file on its own.
if(SWAYLESS_UNITY_BUILD AND CMAKE_VERSION VERSION_GREATER_EQUAL 3.18)
  set_target_properties(_swayless PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(
    src/bind_integrals.cpp src/bind_algebraic_estimator.cpp
    src/bind_tdf.cpp src/bind_profile.cpp src/bind_robust_shapers.cpp src/bind_ramped_profile.cpp src/bind_stepper_schedule.cpp
    src/bind_shaper_config.cpp src/bind_shaper_status.cpp src/bind_lock_info.cpp src/bind_real_time_shaper.cpp
    src/bind_plant.cpp src/bind_maneuver.cpp src/bind_analysis.cpp src/bind_spectrum.cpp
    PROPERTIES UNITY_GROUP bind_a)
  set_source_files_properties(
    src/bind_refined_estimator.cpp src/bind_step_response.cpp src/bind_cramer_rao.cpp src/bind_identify.cpp
    src/module.cpp
    PROPERTIES UNITY_GROUP bind_b)
endif()
target_compile_features(_swayless PRIVATE cxx_std_17)
set_target_properties(_swayless PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${SWAYLESS_PYTHON_PACKAGE_DIR}"
  # multi-config generators: same directory for every configuration
  LIBRARY_OUTPUT_DIRECTORY_DEBUG "${SWAYLESS_PYTHON_PACKAGE_DIR}"
  LIBRARY_OUTPUT_DIRECTORY_RELEASE "${SWAYLESS_PYTHON_PACKAGE_DIR}"
  LIBRARY_OUTPUT_DIRECTORY_RELWITHDEBINFO "${SWAYLESS_PYTHON_PACKAGE_DIR}")
# The module is a numerical workhorse (.run() over 10^6 samples): optimise even
# when the top-level build type is left empty.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  target_compile_options(_swayless PRIVATE -O2)
endif()

# The pure-Python part of the package, copied next to the extension (re-copied
# whenever a file changes: configure_file registers the dependency).
file(GLOB _swayless_py_files CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/swayless/*.py"
  "${CMAKE_CURRENT_SOURCE_DIR}/swayless/*.pyi"
  "${CMAKE_CURRENT_SOURCE_DIR}/swayless/py.typed")
foreach(_f IN LISTS _swayless_py_files)
  get_filename_component(_name "${_f}" NAME)
  configure_file("${_f}" "${SWAYLESS_PYTHON_PACKAGE_DIR}/${_name}" COPYONLY)
endforeach()

# ---- tests -----------------------------------------------------------------------
set(_swayless_py_env
  "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
  "PYTHONDONTWRITEBYTECODE=1"
  "MPLBACKEND=Agg")
# Run from the build directory so that the source package python/swayless (which
# has no compiled extension) is not the one imported.
add_test(NAME python_tests
  COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_tests PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

add_test(NAME python_example_paper_simulation
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/paper_simulation.py"
          --outdir "${CMAKE_CURRENT_BINARY_DIR}/example_figures"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_example_paper_simulation PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

add_test(NAME python_example_refined_estimator
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/refined_estimator.py"
          --outdir "${CMAKE_CURRENT_BINARY_DIR}/example_figures"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_example_refined_estimator PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

add_test(NAME python_example_shaper_family
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/shaper_family.py" --check
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_example_shaper_family PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 120)
add_test(NAME python_example_lock_tradeoff
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/lock_tradeoff.py" --check
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_example_lock_tradeoff PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

add_test(NAME python_example_window_choice
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/window_choice.py" --check
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_example_window_choice PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

# identify() on the runs of a real crane (tests/data/ais-hardware): the drive's latency
# estimated, the fast transient fitted, and the shaper's lock replayed through
# crane_driver --input; the figures this study measured must hold (its --check; docs/real_rigs.md);
# and its residual figure drawn through crane_identify (docs/figures/real_crane_residual.png).
add_test(NAME example_real_crane_study
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/identify/real_crane_study.py" --check
          "--data=${PROJECT_SOURCE_DIR}/tests/data/ais-hardware"
          "$<$<TARGET_EXISTS:crane_driver>:--crane-driver=$<TARGET_FILE:crane_driver>>"
          "$<$<TARGET_EXISTS:crane_identify>:--crane-identify=$<TARGET_FILE:crane_identify>>"
          "$<$<TARGET_EXISTS:crane_identify>:--plot-residual=${CMAKE_CURRENT_BINARY_DIR}/real_crane_residual.png>"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(example_real_crane_study PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)

# examples/python/*.ipynb, executed top to bottom by nbclient in a fresh ipykernel that
# runs this interpreter (their asserts are the test); a notebook committed with outputs
# fails. Executed copies go to <build>/notebooks. Without nbclient/ipykernel the runner
# exits 77 and ctest reports the test as skipped.
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import nbclient, nbformat, ipykernel"
                RESULT_VARIABLE _swayless_notebook_deps OUTPUT_QUIET ERROR_QUIET)
if(NOT _swayless_notebook_deps EQUAL 0)
  message(STATUS "swayless: example_notebooks will be skipped: ${Python_EXECUTABLE} lacks nbclient/nbformat/ipykernel "
                 "(Debian: python3-nbclient python3-ipykernel python3-nbformat)")
endif()
add_test(NAME example_notebooks
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/examples/python/run_notebooks.py"
          --timeout 120 --outdir "${PROJECT_BINARY_DIR}/notebooks"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(example_notebooks PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600
                     SKIP_RETURN_CODE 77)

# Every ```python block of README.md, docs/*.md, python/README.md and examples/*/README.md
# runs, and the ```json crane_driver block of docs/guide.md matches the driver (tests/docs/).
add_test(NAME python_doc_snippets
  COMMAND "${Python_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/tests/docs/run_doc_snippets.py" --root "${PROJECT_SOURCE_DIR}"
          "$<$<TARGET_EXISTS:crane_driver>:--crane-driver=$<TARGET_FILE:crane_driver>>"
  WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(python_doc_snippets PROPERTIES ENVIRONMENT "${_swayless_py_env}" TIMEOUT 600)
