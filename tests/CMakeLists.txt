find_package(GTest REQUIRED)
include(GoogleTest)
# Every folder tests/<name>/ with .cpp files becomes one test binary test_<name>.
file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  get_filename_component(name ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT name STREQUAL "data")
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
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
        SAPPS_BINARY="$<TARGET_FILE:sapps>")
      add_dependencies(test_${name} sapps)
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)
    endif()
  endif()
endforeach()

# A short libFuzzer run of the policy loader (the 10-minute one: BENCHMARKS.md), where clang is installed.
find_program(SAPPS_CLANGXX NAMES clang++-14 clang++)
if(SAPPS_CLANGXX)
  add_test(NAME PolicyFileFuzz.Smoke15s COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz-policy.sh 15 ${CMAKE_BINARY_DIR}/fuzz-smoke)
  set_tests_properties(PolicyFileFuzz.Smoke15s PROPERTIES TIMEOUT 600)
endif()

# A real two-task Slurm array job on a one-node cluster started by the test (skipped without root or slurm).
add_test(NAME Slurm.TwoTaskArray COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm_array_test.sh $<TARGET_FILE:sapps>)
set_tests_properties(Slurm.TwoTaskArray PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
