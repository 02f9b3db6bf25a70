# Install checks: install the current build into a temporary prefix, then use it as a user would.
#
#   ctest `install_and_consume` (FLEXARM_INSTALL_CHECK=consumer, the default): configure, build
#   and run the consumer project examples/embed against the prefix via find_package(flexarm).
#   ctest `python_install` (FLEXARM_INSTALL_CHECK=python): import the flexarm Python module from
#   <prefix>/FLEXARM_PYTHON_INSTALL_DIR with Debian's python3 and run a configuration (docs/python.md).
#
#   cmake -DFLEXARM_BUILD_DIR=... -DFLEXARM_WORK_DIR=... [-DFLEXARM_CONFIG=Release]
#         consumer: -DFLEXARM_SOURCE_DIR=... [-DCMAKE_CXX_COMPILER=...]
#         python:   -DFLEXARM_INSTALL_CHECK=python -DFLEXARM_PYTHON=/usr/bin/python3
#                   -DFLEXARM_PYTHON_INSTALL_DIR=lib/python3/dist-packages
#         -P cmake/test_install.cmake
if(NOT FLEXARM_INSTALL_CHECK)
  set(FLEXARM_INSTALL_CHECK consumer)
endif()
if(FLEXARM_INSTALL_CHECK STREQUAL "consumer")
  set(check_name install_and_consume)
  set(required FLEXARM_BUILD_DIR FLEXARM_SOURCE_DIR FLEXARM_WORK_DIR)
elseif(FLEXARM_INSTALL_CHECK STREQUAL "python")
  set(check_name python_install)
  set(required FLEXARM_BUILD_DIR FLEXARM_WORK_DIR FLEXARM_PYTHON FLEXARM_PYTHON_INSTALL_DIR)
else()
  message(FATAL_ERROR "test_install.cmake: FLEXARM_INSTALL_CHECK must be consumer or python, not '${FLEXARM_INSTALL_CHECK}'")
endif()
foreach(var ${required})
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "test_install.cmake (${FLEXARM_INSTALL_CHECK}): -D${var}=... is required")
  endif()
endforeach()
if(NOT FLEXARM_CONFIG)
  set(FLEXARM_CONFIG Release)
endif()

set(prefix "${FLEXARM_WORK_DIR}/prefix")
file(REMOVE_RECURSE "${FLEXARM_WORK_DIR}")
file(MAKE_DIRECTORY "${FLEXARM_WORK_DIR}")

function(run_step name)
  message(STATUS "[${check_name}] ${name}: ${ARGN}")
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY "${FLEXARM_WORK_DIR}" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "[${check_name}] step '${name}' failed (${rc})")
  endif()
endfunction()

run_step(install
  "${CMAKE_COMMAND}" --install "${FLEXARM_BUILD_DIR}" --prefix "${prefix}" --config "${FLEXARM_CONFIG}")

if(FLEXARM_INSTALL_CHECK STREQUAL "python")
  set(site "${prefix}/${FLEXARM_PYTHON_INSTALL_DIR}")
  file(GLOB modules "${site}/flexarm*.so")
  if(NOT modules)
    message(FATAL_ERROR "[${check_name}] no flexarm*.so in ${site}")
  endif()
  # the module's file must be the installed one, and it must run a configuration
  run_step(import "${CMAKE_COMMAND}" -E env "PYTHONPATH=${site}" "${FLEXARM_PYTHON}" -c
    "import flexarm, sys; p = flexarm.__file__; assert p.startswith(sys.argv[1]), p; c = flexarm.load_config({'simulation': {'t_end': 0.01}}); r = flexarm.run(c); assert len(r['t']) == 11, len(r['t']); print('imported', p)"
    "${site}")
  message(STATUS "[${check_name}] OK")
  return()
endif()

set(consumer_build "${FLEXARM_WORK_DIR}/consumer")
set(configure_args
  -S "${FLEXARM_SOURCE_DIR}/examples/embed" -B "${consumer_build}"
  "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_BUILD_TYPE=${FLEXARM_CONFIG}")
if(CMAKE_CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}")
endif()
run_step(configure "${CMAKE_COMMAND}" ${configure_args})
run_step(build "${CMAKE_COMMAND}" --build "${consumer_build}" --config "${FLEXARM_CONFIG}")

# flexarm::flexarm_rt is what a control computer links: its link line names no SUNDIALS,
# yaml-cpp or Ceres library (Makefile generator: link.txt)
file(GLOB_RECURSE link_files "${consumer_build}/CMakeFiles/flexarm-embed.dir/link.txt")
if(NOT link_files)
  message(FATAL_ERROR "[${check_name}] no link.txt of flexarm-embed under ${consumer_build}")
endif()
file(READ "${link_files}" link_line)
if(NOT link_line MATCHES "libflexarm_rt\\.a")
  message(FATAL_ERROR "[${check_name}] flexarm-embed does not link libflexarm_rt.a: ${link_line}")
endif()
foreach(dep sundials yaml-cpp ceres libflexarm\\.)
  if(link_line MATCHES "${dep}")
    message(FATAL_ERROR "[${check_name}] flexarm-embed links '${dep}' through flexarm::flexarm_rt: ${link_line}")
  endif()
endforeach()
message(STATUS "[${check_name}] flexarm-embed links flexarm_rt without SUNDIALS, yaml-cpp or Ceres")

find_program(consumer_exe NAMES flexarm-embed
  PATHS "${consumer_build}" "${consumer_build}/${FLEXARM_CONFIG}" NO_DEFAULT_PATH)
if(NOT consumer_exe)
  message(FATAL_ERROR "[${check_name}] consumer executable flexarm-embed not found")
endif()
run_step(run "${consumer_exe}")
message(STATUS "[${check_name}] OK")
