# The `flexarm` Python module (pybind11, docs/python.md): one translation unit linked against the
# flexarm library (no library source is compiled again). Output: <build>/python/flexarm*.so, so that
# PYTHONPATH=build/python works; installed to <prefix>/${FLEXARM_PYTHON_INSTALL_DIR}.
# NO_EXTRAS: no LTO / strip (the library it links is not LTO-built; measured: the same ~2 min either way)
pybind11_add_module(flexarm_python MODULE NO_EXTRAS flexarm_module.cpp)
set_target_properties(flexarm_python PROPERTIES
  OUTPUT_NAME flexarm
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(flexarm_python PRIVATE flexarm yaml-cpp)
target_compile_definitions(flexarm_python PRIVATE FLEXARM_VERSION="${PROJECT_VERSION}")
target_compile_options(flexarm_python PRIVATE ${FLEXARM_WARNINGS})
if(TARGET flexarm_identify)
  target_link_libraries(flexarm_python PRIVATE flexarm_identify)
  target_compile_definitions(flexarm_python PRIVATE FLEXARM_PYTHON_IDENTIFY)
endif()

# Debian's python3 looks in /usr/lib/python3/dist-packages (prefix /usr); for another prefix set
# FLEXARM_PYTHON_INSTALL_DIR (e.g. lib/python3.11/dist-packages for /usr/local) or PYTHONPATH.
set(FLEXARM_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Install directory of the flexarm Python module, relative to the prefix")
install(TARGETS flexarm_python LIBRARY DESTINATION ${FLEXARM_PYTHON_INSTALL_DIR})

if(FLEXARM_BUILD_TESTS AND TARGET flexarm-sim)
  set(_py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "FLEXARM_SIM=$<TARGET_FILE:flexarm-sim>"
              "FLEXARM_SOURCE_DIR=${CMAKE_SOURCE_DIR}" "MPLBACKEND=Agg")
  # pytest (Debian python3-pytest) over python/tests; -p no:cacheprovider: no .pytest_cache in the sources
  add_test(NAME python_bindings
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # the examples on a short horizon
  add_test(NAME python_example_nominal
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/examples/python/nominal_plot.py --t-end 0.2
      -o ${CMAKE_BINARY_DIR}/python_examples/nominal.png)
  add_test(NAME python_example_tune
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/examples/python/tune_weight.py --short)
  # cmake --install into a temporary prefix: the module imports from <prefix>/${FLEXARM_PYTHON_INSTALL_DIR}
  add_test(NAME python_install
    COMMAND ${CMAKE_COMMAND} -DFLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR} -DFLEXARM_CONFIG=$<CONFIG>
      -DFLEXARM_WORK_DIR=${CMAKE_BINARY_DIR}/python_install -DFLEXARM_PYTHON=${Python3_EXECUTABLE}
      -DFLEXARM_PYTHON_INSTALL_DIR=${FLEXARM_PYTHON_INSTALL_DIR} -DFLEXARM_INSTALL_CHECK=python
      -P ${CMAKE_SOURCE_DIR}/cmake/test_install.cmake)
  set_tests_properties(python_bindings python_example_nominal python_example_tune python_install PROPERTIES
    LABELS unit TIMEOUT 300 ENVIRONMENT "${_py_env}")
  set_tests_properties(python_install PROPERTIES ENVIRONMENT "FLEXARM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
