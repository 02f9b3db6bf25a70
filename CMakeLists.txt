cmake_minimum_required(VERSION 3.25)
project(flexarm VERSION 0.1.0
        DESCRIPTION "Simulation of a single-link flexible manipulator (beam PDE plant, boundary control)"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(FLEXARM_BUILD_TESTS "Build the flexarm unit tests" ON)
option(FLEXARM_BUILD_APPS "Build the flexarm-sim command line tool" ON)
option(FLEXARM_BUILD_BENCH "Build the benchmarks (if bench/*.cpp exist)" ON)
# Python module `flexarm` (python/, docs/python.md); ON when Debian's python3-dev and pybind11-dev are found
option(FLEXARM_BUILD_PYTHON "Build the flexarm Python module (pybind11)" ON)
# libFuzzer targets (clang; separate build dir, tools/run_fuzzers.sh; docs/hardening.md)
option(FLEXARM_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
# unity batches (fewer, larger units: the sources of one target share most of their Eigen and
# block instantiations, so a full build costs less CPU; docs/architecture.md, "Build cost").
# -DFLEXARM_UNITY=OFF compiles one file per unit, for quick rebuilds of one file.
option(FLEXARM_UNITY "Compile the libraries, apps and test executables in unity batches" ON)
set(CMAKE_UNITY_BUILD ${FLEXARM_UNITY})  # every target below; batches of 8 unless a target says
# A static library does not link, so its objects need not wait for the libraries it uses: the
# Makefile generator then compiles flexarm_rt_core, flexarm_rt, flexarm and flexarm_identify side
# by side instead of one after the other (each is one large unity unit, below).
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)

# ---------------------------------------------------------------------------------------------
# Dependencies (Debian 12 packages, see Makefile `deps`)
# ---------------------------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)                 # SUNDIALS::idas_shared, ...
find_package(yaml-cpp REQUIRED)                 # target yaml-cpp
find_package(CLI11 CONFIG QUIET PATHS /usr/share/cmake/CLI11)   # CLI11::CLI11
# Ceres: parameter identification (flexarm_identify, `flexarm-sim identify`); its config prints
# many STATUS lines even with QUIET.
set(_flexarm_log_level "${CMAKE_MESSAGE_LOG_LEVEL}")
set(CMAKE_MESSAGE_LOG_LEVEL WARNING)
find_package(Ceres QUIET)
set(CMAKE_MESSAGE_LOG_LEVEL "${_flexarm_log_level}")
unset(_flexarm_log_level)
if(FLEXARM_BUILD_TESTS)
  find_package(GTest REQUIRED)                  # GTest::gtest_main
endif()
if(FLEXARM_BUILD_BENCH)
  find_package(benchmark QUIET)                 # benchmark::benchmark
endif()
if(FLEXARM_BUILD_PYTHON)
  # Debian's interpreter (numpy, scipy, pytest are Debian packages), not one first on PATH (pyenv, venv)
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)         # pybind11_add_module
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "flexarm: Python module off (needs python3-dev and pybind11-dev: make deps)")
    set(FLEXARM_BUILD_PYTHON OFF)
  endif()
endif()

# Strict warnings on our own targets only (not -Werror).
set(FLEXARM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow)
# Cold code (flexarm_io_objects, flexarm-sim's own code): -O1 in Release, see flexarm_io_objects below.
set(FLEXARM_COLD_CODE_OPTIONS $<$<CONFIG:Release>:-O1>)

# ---------------------------------------------------------------------------------------------
# Library
# ---------------------------------------------------------------------------------------------
# src/ mirrors include/flexarm/'s layers (docs/architecture.md). The libraries:
#  - flexarm_rt: what a control computer links (docs/embedding.md): the real-time layers
#    (numerics, model, operators, beam, sensors, observer, control), the real-time path
#    (loop/realtime_path) at run-time size and at the paper's 20 nodes, the loop's side of the
#    arm link (loop/udp_arm, loop/arm_packet) and open-loop input tables. Eigen only: no
#    SUNDIALS, yaml-cpp or Ceres. It is two archives: flexarm_rt_core (everything at run-time
#    size) and flexarm_rt (RealTimePath<20>, src/loop/realtime_path_fixed.cpp, on top), so that
#    the simulation, which runs at run-time size, does not compile the fixed-size path.
#  - flexarm: the simulation on top of flexarm_rt_core (plant, closed loop, analysis, config,
#    sweeps, CSV).
set(FLEXARM_SRC ${CMAKE_CURRENT_SOURCE_DIR}/src)
file(GLOB FLEXARM_RT_SOURCES CONFIGURE_DEPENDS
  ${FLEXARM_SRC}/numerics/*.cpp ${FLEXARM_SRC}/model/*.cpp ${FLEXARM_SRC}/operators/*.cpp ${FLEXARM_SRC}/beam/*.cpp
  ${FLEXARM_SRC}/sensors/*.cpp ${FLEXARM_SRC}/observer/*.cpp ${FLEXARM_SRC}/control/*.cpp)
list(APPEND FLEXARM_RT_SOURCES ${FLEXARM_SRC}/loop/realtime_path.cpp ${FLEXARM_SRC}/loop/arm_packet.cpp
  ${FLEXARM_SRC}/loop/udp_arm.cpp ${FLEXARM_SRC}/loop/udp_socket.cpp ${FLEXARM_SRC}/io/input_table.cpp)
set(FLEXARM_RT_FIXED_SOURCES ${FLEXARM_SRC}/loop/realtime_path_fixed.cpp)
file(GLOB FLEXARM_SOURCES CONFIGURE_DEPENDS ${FLEXARM_SRC}/plant/*.cpp ${FLEXARM_SRC}/loop/*.cpp
  ${FLEXARM_SRC}/io/*.cpp)
list(REMOVE_ITEM FLEXARM_SOURCES ${FLEXARM_RT_SOURCES} ${FLEXARM_RT_FIXED_SOURCES})
# the cold part of io/ (below): the config loader and validator, sweeps
file(GLOB FLEXARM_IO_COLD_SOURCES CONFIGURE_DEPENDS ${FLEXARM_SRC}/io/config/*.cpp)
list(APPEND FLEXARM_IO_COLD_SOURCES ${FLEXARM_SRC}/io/sweep.cpp)
list(REMOVE_ITEM FLEXARM_SOURCES ${FLEXARM_IO_COLD_SOURCES})
file(GLOB_RECURSE FLEXARM_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/flexarm/*.hpp)

add_library(flexarm_rt_core STATIC ${FLEXARM_RT_SOURCES})
add_library(flexarm::flexarm_rt_core ALIAS flexarm_rt_core)
set_target_properties(flexarm_rt_core PROPERTIES EXPORT_NAME flexarm_rt_core POSITION_INDEPENDENT_CODE ON)
target_compile_features(flexarm_rt_core PUBLIC cxx_std_17)
target_include_directories(flexarm_rt_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(flexarm_rt_core PRIVATE ${FLEXARM_SRC})  # private headers (src/loop/udp_socket.hpp)
target_link_libraries(flexarm_rt_core PUBLIC Eigen3::Eigen)
target_compile_options(flexarm_rt_core PRIVATE ${FLEXARM_WARNINGS})
# one unity unit: its sources share the Eigen solvers and block instantiations (docs/architecture.md, "Build cost")
set_target_properties(flexarm_rt_core PROPERTIES UNITY_BUILD_BATCH_SIZE 0)

add_library(flexarm_rt STATIC ${FLEXARM_RT_FIXED_SOURCES})
add_library(flexarm::flexarm_rt ALIAS flexarm_rt)
set_target_properties(flexarm_rt PROPERTIES EXPORT_NAME flexarm_rt POSITION_INDEPENDENT_CODE ON)
target_link_libraries(flexarm_rt PUBLIC flexarm_rt_core)
target_compile_options(flexarm_rt PRIVATE ${FLEXARM_WARNINGS})

add_library(flexarm ${FLEXARM_SOURCES} ${FLEXARM_HEADERS})
add_library(flexarm::flexarm ALIAS flexarm)
set_target_properties(flexarm PROPERTIES
  EXPORT_NAME flexarm
  POSITION_INDEPENDENT_CODE ON
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_features(flexarm PUBLIC cxx_std_17)
find_package(Threads REQUIRED)  # std::thread in the sweep runner
# SUNDIALS is private: no public header includes it (src/plant/plant.cpp does). A static libflexarm
# still passes it on as link-only, so flexarmConfig.cmake keeps find_dependency(SUNDIALS).
target_link_libraries(flexarm
  PUBLIC
    flexarm_rt_core
  PRIVATE
    SUNDIALS::idas_shared  # IDAS = IDA + forward sensitivities (plant.cpp)
    SUNDIALS::nvecserial_shared
    SUNDIALS::sunlinsoldense_shared
    SUNDIALS::sunmatrixdense_shared
    yaml-cpp
    Threads::Threads)
target_compile_options(flexarm PRIVATE ${FLEXARM_WARNINGS})
set_target_properties(flexarm PROPERTIES UNITY_BUILD_BATCH_SIZE 0)  # one unity unit, as flexarm_rt_core
target_include_directories(flexarm PRIVATE ${FLEXARM_SRC})
# The cold part of the io layer (src/io/config: YAML loading and validation; src/io/sweep.cpp:
# sweep specs, cases, summaries and statistics) is a unit of its own at -O1 in Release: text
# handling that runs once per run or once per sweep case, on no numerical path, where -O3 bought
# nothing but 4 CPU s of build (docs/architecture.md, "Build cost"). The per-sample output
# (csv_writer.cpp, run_output.cpp) stays at -O3 in flexarm. Its objects go into libflexarm; the
# numbers are the same at any -O (no -ffast-math). It must not instantiate Eigen code, whose weak
# copies the linker could pick for the -O3 code (ctest cold_units_no_eigen).
add_library(flexarm_io_objects OBJECT ${FLEXARM_IO_COLD_SOURCES})
set_target_properties(flexarm_io_objects PROPERTIES POSITION_INDEPENDENT_CODE ON UNITY_BUILD_BATCH_SIZE 0)
target_link_libraries(flexarm_io_objects PRIVATE flexarm_rt_core yaml-cpp)
target_include_directories(flexarm_io_objects PRIVATE ${FLEXARM_SRC})  # src/io/config/schema.hpp
target_compile_options(flexarm_io_objects PRIVATE ${FLEXARM_WARNINGS} ${FLEXARM_COLD_CODE_OPTIONS})
target_sources(flexarm PRIVATE $<TARGET_OBJECTS:flexarm_io_objects>)

# ---------------------------------------------------------------------------------------------
# Parameter identification (Ceres): a separate static library for flexarm-sim and the tests.
# Not installed, so the flexarm package does not depend on Ceres (docs/identification.md).
# ---------------------------------------------------------------------------------------------
file(GLOB FLEXARM_IDENTIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/*.cpp)
if(FLEXARM_IDENTIFY_SOURCES AND (FLEXARM_BUILD_APPS OR FLEXARM_BUILD_TESTS OR FLEXARM_FUZZ))
  if(NOT TARGET Ceres::ceres)
    message(FATAL_ERROR "flexarm-sim identify needs Ceres (Debian: libceres-dev); run `make deps`.")
  endif()
  add_library(flexarm_identify STATIC ${FLEXARM_IDENTIFY_SOURCES})
  set_target_properties(flexarm_identify PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
  target_link_libraries(flexarm_identify PUBLIC flexarm PRIVATE Ceres::ceres)
  target_compile_options(flexarm_identify PRIVATE ${FLEXARM_WARNINGS})
endif()

# ---------------------------------------------------------------------------------------------
# Command line tool: build/flexarm-sim
# ---------------------------------------------------------------------------------------------
file(GLOB FLEXARM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/flexarm-sim/*.cpp)
if(FLEXARM_BUILD_APPS AND FLEXARM_SIM_SOURCES)
  if(NOT TARGET CLI11::CLI11)
    message(FATAL_ERROR "flexarm-sim needs CLI11 (Debian: libcli11-dev); run `make deps`.")
  endif()
  add_executable(flexarm-sim ${FLEXARM_SIM_SOURCES})
  target_link_libraries(flexarm-sim PRIVATE flexarm CLI11::CLI11 yaml-cpp)
  target_compile_definitions(flexarm-sim PRIVATE FLEXARM_VERSION="${PROJECT_VERSION}")
  # cold code as flexarm_io_objects: argument parsing and printing; every numerical path is in the libraries
  target_compile_options(flexarm-sim PRIVATE ${FLEXARM_WARNINGS} ${FLEXARM_COLD_CODE_OPTIONS})
  set_target_properties(flexarm-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  if(TARGET flexarm_identify)
    target_link_libraries(flexarm-sim PRIVATE flexarm_identify)
  endif()
elseif(FLEXARM_BUILD_APPS)
  message(STATUS "flexarm: no apps/flexarm-sim/*.cpp yet, skipping the flexarm-sim target")
endif()

# Fixed-rate loop demo: build/flexarm-rt (docs/embedding.md)
if(FLEXARM_BUILD_APPS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/flexarm-rt/main.cpp AND TARGET CLI11::CLI11)
  find_package(Threads REQUIRED)
  add_executable(flexarm-rt ${CMAKE_CURRENT_SOURCE_DIR}/apps/flexarm-rt/main.cpp)
  target_link_libraries(flexarm-rt PRIVATE flexarm flexarm_rt CLI11::CLI11 Threads::Threads)
  target_compile_options(flexarm-rt PRIVATE ${FLEXARM_WARNINGS})
  set_target_properties(flexarm-rt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

# ---------------------------------------------------------------------------------------------
# Benchmarks
# ---------------------------------------------------------------------------------------------
# Real-time path (bench/rt/, Google Benchmark): build/flexarm-bench (docs/performance.md)
if(FLEXARM_BUILD_BENCH AND TARGET benchmark::benchmark AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/rt/flexarm_bench.cpp)
  add_executable(flexarm-bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/rt/flexarm_bench.cpp)
  target_link_libraries(flexarm-bench PRIVATE flexarm flexarm_rt benchmark::benchmark)
  target_compile_options(flexarm-bench PRIVATE ${FLEXARM_WARNINGS})
  set_target_properties(flexarm-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

file(GLOB FLEXARM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(FLEXARM_BUILD_BENCH AND FLEXARM_BENCH_SOURCES)
  add_executable(flexarm-bench-sim ${FLEXARM_BENCH_SOURCES})
  # sundials_config.h: the bench prints the SUNDIALS version it measured
  target_link_libraries(flexarm-bench-sim PRIVATE flexarm yaml-cpp SUNDIALS::idas_shared)
  if(TARGET benchmark::benchmark)
    target_link_libraries(flexarm-bench-sim PRIVATE benchmark::benchmark)
  endif()
  target_compile_options(flexarm-bench-sim PRIVATE ${FLEXARM_WARNINGS})
  set_target_properties(flexarm-bench-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

# ---------------------------------------------------------------------------------------------
# Install + package config: find_package(flexarm) -> flexarm::flexarm
# ---------------------------------------------------------------------------------------------
set(FLEXARM_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/flexarm)
install(TARGETS flexarm_rt_core flexarm_rt flexarm EXPORT flexarmTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h"
  PATTERN "identify" EXCLUDE)   # flexarm_identify is not installed
if(TARGET flexarm-sim)
  install(TARGETS flexarm-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(EXPORT flexarmTargets
  FILE flexarmTargets.cmake
  NAMESPACE flexarm::
  DESTINATION ${FLEXARM_CMAKE_INSTALL_DIR})

get_target_property(FLEXARM_LIBRARY_TYPE flexarm TYPE)
configure_package_config_file(
  ${CMAKE_CURRENT_SOURCE_DIR}/cmake/flexarmConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/flexarmConfig.cmake
  INSTALL_DESTINATION ${FLEXARM_CMAKE_INSTALL_DIR})
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/flexarmConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)   # 0.x: minor bumps may break the API
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/flexarmConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/flexarmConfigVersion.cmake
  DESTINATION ${FLEXARM_CMAKE_INSTALL_DIR})

# ---------------------------------------------------------------------------------------------
# Tests: label `unit` (default run, `make test`) and `long` (`make test-long`)
# ---------------------------------------------------------------------------------------------
if(FLEXARM_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)

  file(GLOB FLEXARM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  if(FLEXARM_TEST_SOURCES)
    add_executable(flexarm_tests ${FLEXARM_TEST_SOURCES})
    # two batches of 14: the test files share most of their instantiations (the blocks, gtest)
    set_target_properties(flexarm_tests PROPERTIES UNITY_BUILD_BATCH_SIZE 14)
    # test_sensors.cpp compiles Eigen with its own malloc guard
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/tests/test_sensors.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
    target_link_libraries(flexarm_tests PRIVATE flexarm flexarm_rt yaml-cpp GTest::gtest_main)  # flexarm_rt: RealTimePath<20>
    target_compile_options(flexarm_tests PRIVATE ${FLEXARM_WARNINGS})
    target_compile_definitions(flexarm_tests PRIVATE FLEXARM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    if(TARGET flexarm_identify)
      target_link_libraries(flexarm_tests PRIVATE flexarm_identify)
    endif()
    if(TARGET flexarm-sim)
      target_compile_definitions(flexarm_tests PRIVATE FLEXARM_SIM_PATH="$<TARGET_FILE:flexarm-sim>")
      add_dependencies(flexarm_tests flexarm-sim)
    endif()

    # A test is "long" when its suite or its own name starts with `Long`
    # (also under a parameterised-instantiation prefix, e.g. Inst/LongSuite.Case/0).
    set(FLEXARM_LONG_FILTER "Long*:*/Long*:*.Long*")
    gtest_discover_tests(flexarm_tests
      TEST_FILTER "-${FLEXARM_LONG_FILTER}"
      DISCOVERY_TIMEOUT 120
      PROPERTIES LABELS unit)
    gtest_discover_tests(flexarm_tests
      TEST_FILTER "${FLEXARM_LONG_FILTER}"
      DISCOVERY_TIMEOUT 120
      PROPERTIES LABELS long)
  endif()

  # Real-time checks: a separate executable whose global operator new/delete count every heap
  # allocation (replacing them in the main test binary would affect every test).
  file(GLOB FLEXARM_RT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/realtime/*.cpp)
  if(FLEXARM_RT_TEST_SOURCES)
    add_executable(flexarm_realtime_tests ${FLEXARM_RT_TEST_SOURCES})
    # one unity file: each of these units compiles every block itself (Eigen's malloc guard)
    set_target_properties(flexarm_realtime_tests PROPERTIES UNITY_BUILD_BATCH_SIZE 0)
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/tests/realtime/malloc_counter.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
    target_link_libraries(flexarm_realtime_tests PRIVATE flexarm GTest::gtest_main)
    target_include_directories(flexarm_realtime_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_compile_options(flexarm_realtime_tests PRIVATE ${FLEXARM_WARNINGS})
    # Eigen's malloc guard, in this executable only; eigen_guard.hpp keeps it on under NDEBUG.
    target_compile_definitions(flexarm_realtime_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC FLEXARM_COMPILE_BLOCKS_LOCALLY)
    target_compile_options(flexarm_realtime_tests PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/tests/realtime/eigen_guard.hpp)
    gtest_discover_tests(flexarm_realtime_tests TEST_FILTER "-${FLEXARM_LONG_FILTER}" DISCOVERY_TIMEOUT 120 PROPERTIES LABELS unit)
    gtest_discover_tests(flexarm_realtime_tests TEST_FILTER "${FLEXARM_LONG_FILTER}" DISCOVERY_TIMEOUT 120
      PROPERTIES LABELS long TIMEOUT 1800)
  endif()

  # Install this build into a temporary prefix and build/run examples/embed against it.
  add_test(NAME install_and_consume
    COMMAND ${CMAKE_COMMAND}
      -DFLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR}
      -DFLEXARM_SOURCE_DIR=${CMAKE_SOURCE_DIR}
      -DFLEXARM_WORK_DIR=${CMAKE_BINARY_DIR}/install_and_consume
      -DFLEXARM_CONFIG=$<CONFIG>
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/test_install.cmake)
  set_tests_properties(install_and_consume PROPERTIES LABELS unit TIMEOUT 120)

  # Smoke runs of the demo and the benchmark: sanity only (finite statistics, sample counts),
  # no timing thresholds (shared machine).
  if(TARGET flexarm-rt)
    add_test(NAME flexarm_rt_smoke
      COMMAND ${CMAKE_COMMAND} -DFLEXARM_RT=$<TARGET_FILE:flexarm-rt>
        -DFLEXARM_WORK_DIR=${CMAKE_BINARY_DIR}/flexarm_rt_smoke
        -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/test_rt_demo.cmake)
    set_tests_properties(flexarm_rt_smoke PROPERTIES LABELS unit TIMEOUT 60)
  endif()
  # Stored-value test: the shipped configurations' outputs stay byte-identical to the recorded
  # digests (tests/data/output_digests.txt; a change meant to change outputs re-records them).
  if(TARGET flexarm-sim)
    add_test(NAME output_digests
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/output_digests.sh $<TARGET_FILE:flexarm-sim>
        ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(output_digests PROPERTIES LABELS unit TIMEOUT 300)
  endif()
  # The -O1 units (flexarm_io_objects, flexarm-sim) hold no weak copy of an Eigen kernel that
  # the linker could pick for the -O3 code (tools/check_cold_units.sh, docs/architecture.md)
  if(TARGET flexarm-sim)
    add_test(NAME cold_units_no_eigen
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_cold_units.sh ${CMAKE_NM}
        "$<TARGET_OBJECTS:flexarm_io_objects>" ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/flexarm-sim.dir
      COMMAND_EXPAND_LISTS)
    set_tests_properties(cold_units_no_eigen PROPERTIES LABELS unit TIMEOUT 60)
  endif()
  # flexarm-rt against flexarm-sim serve-arm on 127.0.0.1 (docs/embedding.md, "The arm interface")
  if(TARGET flexarm-sim AND TARGET flexarm-rt)
    add_test(NAME udp_arm
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/udp_arm.sh $<TARGET_FILE:flexarm-sim> $<TARGET_FILE:flexarm-rt>
        ${CMAKE_BINARY_DIR}/udp_arm)
    set_tests_properties(udp_arm PROPERTIES LABELS unit TIMEOUT 120)
    # The loopback run is a 1 kHz loop against an arm in another process: it needs serve-arm to
    # produce each sample within the period, which a sanitizer build cannot (its plant sample takes
    # ~20 ms: 103 overruns in 200 periods, measured). Under -fsanitize the UDP code is still tested
    # by test_udp_arm.cpp (a fake arm in the test) and RealTimeUdpArm; this test is disabled there.
    if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
      set_tests_properties(udp_arm PROPERTIES DISABLED TRUE)
    endif()
  endif()
  # The plot scripts (tools/plot_run.py, tools/plot_sweep.py) on small runs and sweeps: every
  # figure layout writes a non-empty PNG (Debian python3-matplotlib, installed by `make deps`).
  find_program(FLEXARM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(FLEXARM_PYTHON3 AND TARGET flexarm-sim)
    add_test(NAME plot_scripts_smoke
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/plot_smoke.sh $<TARGET_FILE:flexarm-sim>
        ${CMAKE_CURRENT_SOURCE_DIR} ${FLEXARM_PYTHON3})
    set_tests_properties(plot_scripts_smoke PROPERTIES LABELS unit TIMEOUT 300)
  endif()
  # The Slurm workflow of docs/sweeps.md on a one-node cluster brought up by the test itself
  # (tools/slurm/test_slurm.sh: installs slurm-wlm + munge if missing, needs root). Label
  # `slurm` only: `make test-slurm`, never part of `make test` (label unit).
  if(TARGET flexarm-sim)
    add_test(NAME slurm_sweep
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/slurm/test_slurm.sh $<TARGET_FILE:flexarm-sim>)
    set_tests_properties(slurm_sweep PROPERTIES LABELS slurm TIMEOUT 1800 RUN_SERIAL TRUE)
  endif()
  # The layer rule of docs/architecture.md over the headers (tools/check_layers.py), and a
  # self-test that the check reports a violation.
  if(FLEXARM_PYTHON3)
    add_test(NAME layer_rule COMMAND ${FLEXARM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_layers.py ${CMAKE_CURRENT_SOURCE_DIR})
    add_test(NAME layer_rule_self_test COMMAND ${FLEXARM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_layers.py --self-test)
    set_tests_properties(layer_rule layer_rule_self_test PROPERTIES LABELS unit TIMEOUT 30)
    # Documented numbers stay true (tools/docs_check.py): the marked examples of README.md and
    # docs/*.md re-run with this build's flexarm-sim and Python module, the printed digits against
    # the quoted ones. Label `docs` only (`make docs-check`, about a minute), not part of `make
    # test`; its self test (a wrong number is caught; no build needed) is a unit test.
    add_test(NAME docs_check_self_test COMMAND ${FLEXARM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_check.py --self-test)
    set_tests_properties(docs_check_self_test PROPERTIES LABELS unit TIMEOUT 30)
    if(TARGET flexarm-sim)
      add_test(NAME docs_check COMMAND ${FLEXARM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_check.py -v
        --root ${CMAKE_CURRENT_SOURCE_DIR} --build ${CMAKE_BINARY_DIR})
      set_tests_properties(docs_check PROPERTIES LABELS docs TIMEOUT 900)
    endif()
  endif()
  # Second compiler: clang++ -fsyntax-only with FLEXARM_WARNINGS and -Werror over every .cpp of
  # src/, apps/ and fuzz/ (tools/clang_syntax_check.sh, docs/hardening.md). g++ builds everything
  # else; this keeps the sources valid C++17 for clang (`make fuzz`). Skipped (exit 77) only when
  # no clang++ is installed (Debian `clang`, part of `make deps`).
  find_program(FLEXARM_CLANG_CXX NAMES clang++ clang++-14 DOC "clang++ for the clang_syntax_check test")
  # the cache skips files unchanged (with all their headers) since their last clean check
  set(_flexarm_clang_args -j 2 --cache ${CMAKE_BINARY_DIR}/clang_syntax_check_cache)
  if(FLEXARM_CLANG_CXX)
    list(APPEND _flexarm_clang_args --cxx ${FLEXARM_CLANG_CXX})
  endif()
  get_target_property(_flexarm_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  foreach(dir ${_flexarm_eigen_includes})
    list(APPEND _flexarm_clang_args --isystem ${dir})
  endforeach()
  add_test(NAME clang_syntax_check
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/clang_syntax_check.sh ${_flexarm_clang_args}
      ${CMAKE_CURRENT_SOURCE_DIR} -- ${FLEXARM_WARNINGS})
  set_tests_properties(clang_syntax_check PROPERTIES LABELS unit TIMEOUT 600 PROCESSORS 2 SKIP_RETURN_CODE 77)
  unset(_flexarm_clang_args)
  unset(_flexarm_eigen_includes)
  if(TARGET flexarm-bench)
    add_test(NAME flexarm_bench_smoke
      COMMAND flexarm-bench --benchmark_min_time=0.001 "--benchmark_filter=^BM_(LoopStep|ObserverStep_FD|ControllerStep_Fixed)/(8|20)$")
    set_tests_properties(flexarm_bench_smoke PROPERTIES LABELS unit TIMEOUT 20)
  endif()
endif()

# Python module and its tests (label unit)
if(FLEXARM_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# Fuzz targets (libFuzzer with FLEXARM_FUZZ=ON; otherwise corpus replay smoke tests, label unit)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt AND (FLEXARM_FUZZ OR FLEXARM_BUILD_TESTS))
  add_subdirectory(fuzz)
endif()
