find_package(GTest REQUIRED)
include(GoogleTest)
# The ASan + UBSan build of scripts/test.sh --sanitize (its own build folder, flags from the script):
# only what does not load LibTorch, which is not built with ASan: not tests/rl/, and not the *cli.cpp
# files, which test the sapps binary. `ninja sanitize_tests` builds them. A test elsewhere that runs
# the binary gets a normal build's (SAPPS_SANITIZE_BINARY).
option(SAPPS_SANITIZE "Build only the test suites that a sanitizer build can run" OFF)
set(SAPPS_SANITIZE_BINARY "${CMAKE_SOURCE_DIR}/build/sapps" CACHE FILEPATH "The sapps a sanitizer build's tests run")
set(sapps_binary $<TARGET_FILE:sapps>)
if(SAPPS_SANITIZE)
  add_custom_target(sanitize_tests)
  set(sapps_binary ${SAPPS_SANITIZE_BINARY})
endif()
# Every folder tests/<name>/ with .cpp files becomes one test binary test_<name>.
file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  get_filename_component(name ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT name STREQUAL "data")
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(SAPPS_SANITIZE)
      list(FILTER srcs EXCLUDE REGEX "cli\\.cpp$")
      if(name STREQUAL "rl")
        set(srcs "")
      endif()
    endif()
    if(srcs)
      add_executable(test_${name} ${srcs})
      # Only tests/rl/ links LibTorch (its start-up costs ~0.8 s per test process).
      if(name STREQUAL "rl")
        set(floor sapps_exp)
      else()
        set(floor sapps_exp_config sapps_control sapps_deploy)
      endif()
      target_link_libraries(test_${name} PRIVATE ${floor} nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
      target_compile_definitions(test_${name} PRIVATE
        SAPPS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
        SAPPS_CONFIG_DIR="${CMAKE_SOURCE_DIR}/configs"
        SAPPS_BINARY="${sapps_binary}")
      if(SAPPS_SANITIZE)
        add_dependencies(sanitize_tests test_${name})
      else()
        add_dependencies(test_${name} sapps)
      endif()
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)
    endif()
  endif()
endforeach()

# A short libFuzzer run of each loader (scripts/fuzz.sh's targets; the 10-minute runs: BENCHMARKS.md),
# where clang is installed.
find_program(SAPPS_CLANGXX NAMES clang++-14 clang++)
if(SAPPS_CLANGXX AND NOT SAPPS_SANITIZE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh)
  execute_process(COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh --list OUTPUT_VARIABLE fuzz_targets
                  OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  string(REPLACE "\n" ";" fuzz_targets "${fuzz_targets}")
  foreach(target ${fuzz_targets})
    add_test(NAME Fuzz.${target}.Smoke15s COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh ${target} 15 ${CMAKE_BINARY_DIR}/fuzz-smoke/${target})
    set_tests_properties(Fuzz.${target}.Smoke15s PROPERTIES TIMEOUT 600)
  endforeach()
endif()

# A real two-task Slurm array job on a one-node cluster started by the test (skipped without root or slurm).
if(NOT SAPPS_SANITIZE)
  add_test(NAME Slurm.TwoTaskArray COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm_array_test.sh $<TARGET_FILE:sapps>)
  set_tests_properties(Slurm.TwoTaskArray PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()
