# The Python package: build/python/sapps/ holds the extension (_sapps) and the package's .py files, so
# that PYTHONPATH=build/python imports it. Debian's pybind11 and /usr/bin/python3 (its numpy).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_sapps sapps_module.cpp policy_binding.cpp)
target_link_libraries(_sapps PRIVATE sapps_exp_config sapps_deploy)  # the task registry, no LibTorch
set(package_dir ${CMAKE_BINARY_DIR}/python/sapps)
set_target_properties(_sapps PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
file(GLOB package_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sapps/*.py)
foreach(f ${package_files})
  get_filename_component(n ${f} NAME)
  configure_file(${f} ${package_dir}/${n} COPYONLY)
endforeach()
# Where the package finds configs/ (a preset name such as "thesis" or "mujoco/halfcheetah").
file(GENERATE OUTPUT ${package_dir}/_paths.py
     CONTENT "CONFIG_DIR = \"${CMAKE_SOURCE_DIR}/configs\"\nSAPPS_BINARY = \"$<TARGET_FILE:sapps>\"\n")
if(SAPPS_BUILD_TESTS)
  add_test(NAME Python.Tests COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tests -v)
  set_tests_properties(Python.Tests PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SAPPS_BINARY=$<TARGET_FILE:sapps>"
                       TIMEOUT 600)
  # The same package against the real Gymnasium, each version in its own interpreter; skipped (exit 77)
  # where ../shared/vendor is not beside the source tree.
  foreach(version 0.29.1 1.3.0)
    add_test(NAME Python.Gymnasium-${version}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/with_gymnasium.py ${version})
    set_tests_properties(Python.Gymnasium-${version} PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SAPPS_BINARY=$<TARGET_FILE:sapps>"
                         SKIP_RETURN_CODE 77 TIMEOUT 600)
  endforeach()
endif()
