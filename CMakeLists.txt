cmake_minimum_required(VERSION 3.25)
project(sapps VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Portable baseline for this project's machines; never -march=native in committed flags.
set(SAPPS_ARCH_FLAGS -mavx2 -mfma)
add_compile_options(-Wall -Wextra ${SAPPS_ARCH_FLAGS} -fopenmp-simd)
set(CMAKE_CXX_FLAGS_RELEASE "-O3")
# Programs record only the shared libraries they use: binaries that never call LibTorch do not load
# it (it costs ~0.8 s at start-up).
add_link_options(-Wl,--as-needed)

option(SAPPS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SAPPS_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SAPPS_BUILD_PYTHON "Build the Python package (pybind11)" ON)
# Debian's interpreter, which sees Debian's numpy (a pyenv python3 on PATH does not).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the bindings and their tests")
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3 fftw3f)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Torch REQUIRED)  # Debian's libtorch-dev (CPU); used only by rl/
find_package(mujoco REQUIRED)  # Debian's libmujoco-dev (2.2.2); used by envs/mujoco/

# One static library per floor; each floor links only the floors below it.
function(sapps_floor name dir)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.cpp ${CMAKE_SOURCE_DIR}/${dir}/*/*.cpp)  # a floor and its task folders
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()  # a floor that has only headers so far
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

find_package(ZLIB REQUIRED)  # zlib1g-dev (with libpng-dev): checkpoint archives are ZIP files
sapps_floor(sapps_core core Threads::Threads PNG::PNG ZLIB::ZLIB PkgConfig::TOMLPP)
sapps_floor(sapps_optics optics sapps_core Eigen3::Eigen PkgConfig::FFTW3)
# The readout kernel's AVX-512 copy; the code picks it at run time only on CPUs that have it.
set_source_files_properties(${CMAKE_SOURCE_DIR}/optics/pupil_readout_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw;-mprefer-vector-width=512")
sapps_floor(sapps_envs envs sapps_optics PkgConfig::TOMLPP nlohmann_json::nlohmann_json mujoco::mujoco)
target_compile_definitions(sapps_envs PRIVATE SAPPS_MUJOCO_MODEL_DIR="${CMAKE_SOURCE_DIR}/models/mujoco")
sapps_floor(sapps_control control sapps_envs)
# The real-time policy runtime: no LibTorch, no envs (a controller links only this and core).
sapps_floor(sapps_deploy deploy sapps_core)
# LibTorch stays inside rl/ (networks, PPO, regularisers); rl's headers that exp/ and apps/ include
# are torch-free.
sapps_floor(sapps_rl rl sapps_envs sapps_deploy ${TORCH_LIBRARIES})
# Adam's per-element square root vectorises only without errno (the values are never negative).
set_source_files_properties(${CMAKE_SOURCE_DIR}/rl/adam_kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
# exp/'s configs need no LibTorch: they are their own library, so that programs and tests that only
# read configs do not load it (Torch's CMake forces libtorch_cpu into every binary that links it).
# The task registry and its specs are here too: the Python module asks them for its envs.
file(GLOB task_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/exp/tasks/*.cpp)
set(exp_config_srcs ${CMAKE_SOURCE_DIR}/exp/train_config_io.cpp ${CMAKE_SOURCE_DIR}/exp/report.cpp
                    ${CMAKE_SOURCE_DIR}/exp/config_diff.cpp
                    ${CMAKE_SOURCE_DIR}/exp/tensorboard_writer.cpp
                    ${CMAKE_SOURCE_DIR}/exp/task_config_list.cpp ${CMAKE_SOURCE_DIR}/exp/task_registry.cpp
                    ${CMAKE_SOURCE_DIR}/exp/env_presets.cpp
                    ${CMAKE_SOURCE_DIR}/exp/train_envs.cpp ${task_srcs})
add_library(sapps_exp_config STATIC ${exp_config_srcs})
target_include_directories(sapps_exp_config PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(sapps_exp_config PUBLIC sapps_envs)
file(GLOB exp_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/exp/*.cpp)
list(REMOVE_ITEM exp_srcs ${exp_config_srcs})
add_library(sapps_exp STATIC ${exp_srcs})
target_include_directories(sapps_exp PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(sapps_exp PUBLIC sapps_exp_config sapps_rl sapps_control)

file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/*.cpp)
add_executable(sapps ${app_srcs})
target_link_libraries(sapps PRIVATE sapps_exp CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(sapps PRIVATE SAPPS_CONFIG_DIR="${CMAKE_SOURCE_DIR}/configs")

if(SAPPS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # The canonical Gymnasium models next to the clone, when there (the tests skip without them).
  target_compile_definitions(test_envs PRIVATE SAPPS_SHARED_MODELS="${CMAKE_SOURCE_DIR}/../shared/mujoco-models")
endif()
if(SAPPS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SAPPS_BUILD_PYTHON)
  add_subdirectory(python)
endif()
