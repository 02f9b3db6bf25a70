# ctest `install_and_consume`: install the current build into a temporary prefix, then
# configure, build and run the consumer project examples/embed against it via
# find_package(flexarm).
#
#   cmake -DFLEXARM_BUILD_DIR=... -DFLEXARM_SOURCE_DIR=... -DFLEXARM_WORK_DIR=...
#         [-DFLEXARM_CONFIG=Release] [-DCMAKE_CXX_COMPILER=...] -P cmake/test_install.cmake
foreach(var FLEXARM_BUILD_DIR FLEXARM_SOURCE_DIR FLEXARM_WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "test_install.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT FLEXARM_CONFIG)
  set(FLEXARM_CONFIG Release)
endif()

set(prefix "${FLEXARM_WORK_DIR}/prefix")
set(consumer_build "${FLEXARM_WORK_DIR}/consumer")
file(REMOVE_RECURSE "${FLEXARM_WORK_DIR}")
file(MAKE_DIRECTORY "${FLEXARM_WORK_DIR}")

function(run_step name)
  message(STATUS "[install_and_consume] ${name}: ${ARGN}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "[install_and_consume] step '${name}' failed (${rc})")
  endif()
endfunction()

run_step(install
  "${CMAKE_COMMAND}" --install "${FLEXARM_BUILD_DIR}" --prefix "${prefix}" --config "${FLEXARM_CONFIG}")

set(configure_args
  -S "${FLEXARM_SOURCE_DIR}/examples/embed" -B "${consumer_build}"
  "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_BUILD_TYPE=${FLEXARM_CONFIG}")
if(CMAKE_CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}")
endif()
run_step(configure "${CMAKE_COMMAND}" ${configure_args})
run_step(build "${CMAKE_COMMAND}" --build "${consumer_build}" --config "${FLEXARM_CONFIG}")

find_program(consumer_exe NAMES flexarm-embed
  PATHS "${consumer_build}" "${consumer_build}/${FLEXARM_CONFIG}" NO_DEFAULT_PATH)
if(NOT consumer_exe)
  message(FATAL_ERROR "[install_and_consume] consumer executable flexarm-embed not found")
endif()
run_step(run "${consumer_exe}")
message(STATUS "[install_and_consume] OK")
