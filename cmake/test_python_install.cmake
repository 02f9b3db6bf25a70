# ctest `python_install`: cmake --install the build into a temporary prefix and import the flexarm
# Python module from <prefix>/FLEXARM_PYTHON_INSTALL_DIR with Debian's python3 (docs/python.md).
#
#   cmake -DFLEXARM_BUILD_DIR=... -DFLEXARM_WORK_DIR=... -DFLEXARM_PYTHON=/usr/bin/python3
#         -DFLEXARM_PYTHON_INSTALL_DIR=lib/python3/dist-packages [-DFLEXARM_CONFIG=Release] -P cmake/test_python_install.cmake
foreach(var FLEXARM_BUILD_DIR FLEXARM_WORK_DIR FLEXARM_PYTHON FLEXARM_PYTHON_INSTALL_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "test_python_install.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT FLEXARM_CONFIG)
  set(FLEXARM_CONFIG Release)
endif()
set(prefix "${FLEXARM_WORK_DIR}/prefix")
file(REMOVE_RECURSE "${FLEXARM_WORK_DIR}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${FLEXARM_BUILD_DIR}" --prefix "${prefix}" --config "${FLEXARM_CONFIG}"
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "[python_install] cmake --install failed (${rc})")
endif()
set(site "${prefix}/${FLEXARM_PYTHON_INSTALL_DIR}")
file(GLOB modules "${site}/flexarm*.so")
if(NOT modules)
  message(FATAL_ERROR "[python_install] no flexarm*.so in ${site}")
endif()
# the module's file must be the installed one, and it must run a configuration
execute_process(COMMAND "${CMAKE_COMMAND}" -E env "PYTHONPATH=${site}" "${FLEXARM_PYTHON}" -c
  "import flexarm, sys; p = flexarm.__file__; assert p.startswith(sys.argv[1]), p; c = flexarm.load_config({'simulation': {'t_end': 0.01}}); r = flexarm.run(c); assert len(r['t']) == 11, len(r['t']); print('imported', p)"
  "${site}" WORKING_DIRECTORY "${FLEXARM_WORK_DIR}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "[python_install] importing the installed module failed (${rc})")
endif()
message(STATUS "[python_install] OK")
