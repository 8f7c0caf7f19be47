find_package(GTest REQUIRED)
include(GoogleTest)
# One test binary per floor: tests/<floor>/*.cpp
function(sapps_test_binary name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(srcs)
    add_executable(${name} ${srcs})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      SAPPS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
      SAPPS_CONFIG_DIR="${CMAKE_SOURCE_DIR}/configs"
      SAPPS_BINARY="$<TARGET_FILE:sapps>")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  endif()
endfunction()
sapps_test_binary(test_core core sapps_core)
sapps_test_binary(test_optics optics sapps_optics nlohmann_json::nlohmann_json)
sapps_test_binary(test_envs envs sapps_envs)
sapps_test_binary(test_control control sapps_control)
sapps_test_binary(test_apps apps sapps_control)
