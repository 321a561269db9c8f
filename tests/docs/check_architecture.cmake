# The layout rules of docs/architecture.md, checked over the whole include tree:
#  1. layering: a header of include/swayless/<layer>/ (any depth) includes swayless
#     headers of the layers below it only (the table below); core.hpp includes no
#     sim/ header; the adapters (examples/aruco, realsense, stepper headers) include
#     no sim/ header either;
#  2. one concept per file: no header of include/ is longer than max_lines;
#  3. the forwarding headers left at the old flat paths (include/swayless/*.hpp but
#     core.hpp, swayless.hpp, version.hpp) hold one swayless include and nothing
#     else of code;
#  4. every header has its line in docs/architecture.md's tables, and no other;
#  5. no file of the project refers to a document outside the repository.
#   cmake -DSOURCE_DIR=... -P check_architecture.cmake
cmake_minimum_required(VERSION 3.16)
set(errors "")
set(max_lines 700)

# What each layer may include (besides itself and the standard library / Eigen).
set(allowed_common "common")
set(allowed_model "common")
set(allowed_estimate "common;model")
set(allowed_design "common;model")
set(allowed_shaper "common;model;estimate;design")
set(allowed_sim "common;model;estimate;design;shaper")
set(layers common model estimate design shaper sim)

file(GLOB_RECURSE headers RELATIVE ${SOURCE_DIR}/include/swayless ${SOURCE_DIR}/include/swayless/*.hpp)
list(SORT headers)
set(top_level core.hpp swayless.hpp version.hpp)
set(forwarding "")
foreach(name IN LISTS headers)
  set(path ${SOURCE_DIR}/include/swayless/${name})
  file(STRINGS ${path} lines)
  list(LENGTH lines n)
  if(n GREATER max_lines)
    string(APPEND errors "  include/swayless/${name} has ${n} lines (at most ${max_lines}: one concept per file)\n")
  endif()
  file(STRINGS ${path} includes REGEX "^#include [\"<]swayless/")
  if(name MATCHES "/")
    string(REGEX REPLACE "/.*" "" layer "${name}")
    if(NOT layer IN_LIST layers)
      string(APPEND errors "  include/swayless/${name} is in ${layer}/, which is no layer of docs/architecture.md\n")
      continue()
    endif()
    foreach(inc IN LISTS includes)
      string(REGEX REPLACE "^#include [\"<]swayless/([^\">]+)[\">].*" "\\1" target "${inc}")
      if(NOT target MATCHES "/")
        if(NOT target STREQUAL "version.hpp")
          string(APPEND errors "  include/swayless/${name} includes the top-level swayless/${target}\n")
        endif()
        continue()
      endif()
      string(REGEX REPLACE "/.*" "" to "${target}")
      if(NOT to STREQUAL layer AND NOT to IN_LIST allowed_${layer})
        string(APPEND errors "  include/swayless/${name} (${layer}) includes swayless/${target} (${to}): not allowed\n")
      endif()
    endforeach()
  elseif(name IN_LIST top_level)
    if(name STREQUAL "core.hpp")
      foreach(inc IN LISTS includes)
        if(inc MATCHES "swayless/sim/")
          string(APPEND errors "  include/swayless/core.hpp includes a simulation header: ${inc}\n")
        endif()
      endforeach()
    endif()
  else()
    # a forwarding header: one include, no declarations
    list(APPEND forwarding ${name})
    list(LENGTH includes n_includes)
    file(STRINGS ${path} code REGEX "^[^#/ ]")
    if(NOT n_includes EQUAL 1 OR code)
      string(APPEND errors "  include/swayless/${name} is neither core.hpp, swayless.hpp, version.hpp nor a one-line forwarding header\n")
    endif()
  endif()
endforeach()

# The adapters never see the simulation.
file(GLOB adapters RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/examples/aruco/*.hpp ${SOURCE_DIR}/examples/realsense/*.hpp
     ${SOURCE_DIR}/examples/stepper/*.hpp)
foreach(f IN LISTS adapters)
  file(STRINGS ${SOURCE_DIR}/${f} hits REGEX "#include [\"<]swayless/sim/")
  if(hits)
    string(APPEND errors "  ${f} includes a simulation header: ${hits}\n")
  endif()
endforeach()

# Every header has its line in docs/architecture.md, and every header listed there exists.
file(STRINGS ${SOURCE_DIR}/docs/architecture.md rows REGEX "^\\| `[a-z_/0-9]+\\.hpp` \\|")
set(listed "")
foreach(row IN LISTS rows)
  string(REGEX REPLACE "^\\| `([a-z_/0-9]+\\.hpp)` \\|.*" "\\1" name "${row}")
  list(APPEND listed ${name})
  if(NOT EXISTS ${SOURCE_DIR}/include/swayless/${name})
    string(APPEND errors "  docs/architecture.md lists include/swayless/${name}, which does not exist\n")
  endif()
endforeach()
foreach(name IN LISTS headers)
  if(NOT name IN_LIST listed)
    string(APPEND errors "  include/swayless/${name} has no line in docs/architecture.md\n")
  endif()
endforeach()

# Documents outside the repository: the design notes and the shared folder the
# project was written from are not part of it.
set(outside_names "DESIGN\\.md" "\\.\\./shared/" "/work/shared")
# (the folders recursively; the top-level files not: GLOB_RECURSE would also find
# every *.md of a build tree inside the source tree, while another test writes some)
file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR}
     ${SOURCE_DIR}/include/* ${SOURCE_DIR}/python/swayless/* ${SOURCE_DIR}/python/src/* ${SOURCE_DIR}/python/tests/*
     ${SOURCE_DIR}/examples/* ${SOURCE_DIR}/tests/* ${SOURCE_DIR}/benchmarks/* ${SOURCE_DIR}/scripts/*
     ${SOURCE_DIR}/cmake/*)
file(GLOB top_files RELATIVE ${SOURCE_DIR}
     ${SOURCE_DIR}/docs/*.md ${SOURCE_DIR}/*.md ${SOURCE_DIR}/CMakeLists.txt
     ${SOURCE_DIR}/python/*.md ${SOURCE_DIR}/python/*.py ${SOURCE_DIR}/python/*.toml)
list(APPEND files ${top_files})
foreach(f IN LISTS files)
  if(f MATCHES "(fuzz_corpus|/corpus/|\\.png$|\\.csv$)" OR f STREQUAL "tests/docs/check_architecture.cmake")
    continue()
  endif()
  foreach(name IN LISTS outside_names)
    file(STRINGS ${SOURCE_DIR}/${f} hits REGEX "${name}")
    if(hits)
      string(APPEND errors "  ${f} refers to a document outside the repository (${name}): ${hits}\n")
    endif()
  endforeach()
endforeach()

if(errors)
  message(FATAL_ERROR "docs/architecture.md's rules are broken:\n${errors}")
endif()
list(LENGTH headers n_headers)
list(LENGTH forwarding n_forwarding)
list(LENGTH files n_files)
message(STATUS "architecture rules hold: ${n_headers} headers (${n_forwarding} forwarding), ${n_files} files checked")
