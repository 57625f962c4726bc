# The C++ parts of csgbench: our evaluator (evaluator/), the CGAL baselines (baselines/cgal/)
# and kigumi (baselines/cgal/kigumi/).
#
# Two ways this is built:
# * `make build` (development, what `make bench` / `make test` use): plain CMake in build/main,
#   each Python extension written next to its Python package in the source tree, so the
#   editable install finds it and a rebuild is just an incremental `cmake --build`.
# * `pip install .` (a wheel): scikit-build-core runs this file and the modules are installed
#   into the wheel. For `pip install -e .` nothing native is built here (make build does it).
cmake_minimum_required(VERSION 3.18...3.31)
project(csgbench LANGUAGES CXX)

if(SKBUILD_STATE STREQUAL "editable")
  message(STATUS "csgbench: editable install; native modules are built by `make build`")
  return()
endif()

option(CSGBENCH_BUILD_NCSG "build the ncsg evaluator" ON)
option(CSGBENCH_BUILD_CGAL "build the CGAL baselines (needs libcgal-dev)" ON)
option(CSGBENCH_BUILD_KIGUMI "build the kigumi baseline (needs CGAL and make build's prepare step)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Place a Python extension module: next to its package in the source tree for development
# builds, or into the wheel under `package_dir` for scikit-build-core builds.
function(csgbench_python_module target package_dir)
  if(DEFINED SKBUILD)
    install(TARGETS ${target} LIBRARY DESTINATION csgbench/${package_dir})
  else()
    set_target_properties(${target} PROPERTIES
      LIBRARY_OUTPUT_DIRECTORY "${PROJECT_SOURCE_DIR}/${package_dir}"
      LIBRARY_OUTPUT_DIRECTORY_RELEASE "${PROJECT_SOURCE_DIR}/${package_dir}"
      LIBRARY_OUTPUT_DIRECTORY_RELWITHDEBINFO "${PROJECT_SOURCE_DIR}/${package_dir}"
      LIBRARY_OUTPUT_DIRECTORY_DEBUG "${PROJECT_SOURCE_DIR}/${package_dir}")
  endif()
endfunction()

enable_testing()
if(CSGBENCH_BUILD_NCSG)
  add_subdirectory(evaluator)
endif()
if(CSGBENCH_BUILD_CGAL)
  add_subdirectory(baselines/cgal)
endif()
