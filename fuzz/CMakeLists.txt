# Fuzz targets (docs/hardening.md). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
#
#  - Always (with the tests): a replay executable fuzz_replay_<name> per target, built with the
#    ordinary compiler and replay_main.cpp, and a ctest `fuzz_smoke_<name>` (label unit) that
#    replays the checked-in corpus fuzz/corpus/<name>/.
#  - With -DFLEXARM_FUZZ=ON and clang: libFuzzer executables fuzz_<name> (-fsanitize=fuzzer,
#    address, undefined). Use a separate build directory; tools/run_fuzzers.sh configures it.
file(GLOB FLEXARM_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)

foreach(src ${FLEXARM_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  set(libs flexarm yaml-cpp)
  if(name STREQUAL "fuzz_identify_data")
    if(NOT TARGET flexarm_identify)
      continue()
    endif()
    list(APPEND libs flexarm_identify)
  endif()
  if(FLEXARM_FUZZ)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${libs})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  elseif(FLEXARM_BUILD_TESTS)
    add_executable(fuzz_replay_${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${libs})
    target_compile_options(fuzz_replay_${name} PRIVATE ${FLEXARM_WARNINGS})
    set_target_properties(fuzz_replay_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_test(NAME fuzz_smoke_${name}
      COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_smoke_${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endforeach()
