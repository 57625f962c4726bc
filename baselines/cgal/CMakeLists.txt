# The CGAL baselines: the nanobind module `baselines._cgal` (Nef polyhedra and corefinement).
#
# CGAL 5.5 is header-only: it needs its headers, Boost's headers, and GMP + MPFR to link.
# find_package(CGAL) is avoided on purpose (its CMake files do not follow CMake 4's policies);
# plain include directories and libraries are enough. Without CGAL the module is skipped with
# a warning, and the Python evaluators report themselves unavailable.
find_path(CSGBENCH_CGAL_INCLUDE_DIR CGAL/Nef_polyhedron_3.h)
find_path(CSGBENCH_BOOST_INCLUDE_DIR boost/version.hpp)
find_path(CSGBENCH_GMP_INCLUDE_DIR gmp.h)
find_path(CSGBENCH_MPFR_INCLUDE_DIR mpfr.h)
find_library(CSGBENCH_GMP_LIBRARY gmp)
find_library(CSGBENCH_MPFR_LIBRARY mpfr)

if(NOT CSGBENCH_CGAL_INCLUDE_DIR)
  message(WARNING "csgbench: CGAL headers not found; install libcgal-dev. "
                  "The CGAL baselines (cgal-nef, cgal-corefine) are not built.")
  return()
endif()
set(_missing "")
if(NOT CSGBENCH_BOOST_INCLUDE_DIR)
  list(APPEND _missing "Boost headers (libboost-dev)")
endif()
if(NOT CSGBENCH_GMP_INCLUDE_DIR OR NOT CSGBENCH_GMP_LIBRARY)
  list(APPEND _missing "GMP (libgmp-dev)")
endif()
if(NOT CSGBENCH_MPFR_INCLUDE_DIR OR NOT CSGBENCH_MPFR_LIBRARY)
  list(APPEND _missing "MPFR (libmpfr-dev)")
endif()
if(_missing)
  list(JOIN _missing ", " _missing)
  message(WARNING "csgbench: CGAL needs ${_missing}, not found. "
                  "The CGAL baselines (cgal-nef, cgal-corefine) are not built.")
  return()
endif()

nanobind_add_module(_cgal NB_STATIC module.cpp program.cpp input.cpp nef.cpp corefine.cpp)
target_include_directories(_cgal SYSTEM PRIVATE
  ${CSGBENCH_CGAL_INCLUDE_DIR} ${CSGBENCH_BOOST_INCLUDE_DIR}
  ${CSGBENCH_GMP_INCLUDE_DIR} ${CSGBENCH_MPFR_INCLUDE_DIR})
target_link_libraries(_cgal PRIVATE ${CSGBENCH_MPFR_LIBRARY} ${CSGBENCH_GMP_LIBRARY})
target_compile_features(_cgal PRIVATE cxx_std_17)
# CGAL's interval arithmetic changes the rounding mode: gcc must not assume the default one.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(_cgal PRIVATE -frounding-math)
endif()
csgbench_python_module(_cgal baselines)

# kigumi, on the same CGAL (its own target: C++20, a private Boost 1.81).
if(CSGBENCH_BUILD_KIGUMI)
  add_subdirectory(kigumi)
endif()
