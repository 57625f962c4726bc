# ncsg: the exact non-incremental CSG evaluator (a C++ core library, its Python extension
# evaluator._ncsg, and C++ unit tests registered with CTest).
find_path(NCSG_GMP_INCLUDE_DIR gmpxx.h REQUIRED)
find_library(NCSG_GMP_LIBRARY gmp REQUIRED)
find_library(NCSG_GMPXX_LIBRARY gmpxx REQUIRED)
find_package(Threads REQUIRED)
# oneTBB: the work-stealing scheduler of parallel.hpp (libtbb-dev)
find_package(TBB REQUIRED)

set(NCSG_SOURCES
  src/predicates.cpp
  src/implicit_point.cpp
  src/mesh.cpp
  src/bvh.cpp
  src/tritri.cpp
  src/validate.cpp
  src/octree.cpp
  src/intersect.cpp
  src/tessellate.cpp
  src/csg_tree.cpp
  src/classify.cpp
  src/output.cpp
  src/equivalent.cpp
  src/ncsg.cpp
  src/trim.cpp
  src/cell_trim.cpp
  src/convex_kill.cpp
  src/relevance.cpp
  src/general.cpp
)

add_library(ncsg_core STATIC ${NCSG_SOURCES})
target_include_directories(ncsg_core PUBLIC src ${NCSG_GMP_INCLUDE_DIR})
target_link_libraries(ncsg_core PUBLIC ${NCSG_GMPXX_LIBRARY} ${NCSG_GMP_LIBRARY} TBB::tbb Threads::Threads)
# Exactness relies on IEEE arithmetic as written: no fast-math, no contraction into FMA
# (the filters' error bounds are derived for separately rounded operations).
target_compile_options(ncsg_core PUBLIC -fno-fast-math -ffp-contract=off)
target_compile_options(ncsg_core PRIVATE -Wall -Wextra -Wno-sign-compare -Wno-unused-parameter)

nanobind_add_module(_ncsg NB_STATIC src/bindings.cpp)
target_link_libraries(_ncsg PRIVATE ncsg_core)
csgbench_python_module(_ncsg evaluator)

nanobind_add_module(_ncsg_bench NB_STATIC src/bench_bindings.cpp)
target_link_libraries(_ncsg_bench PRIVATE ncsg_core)
csgbench_python_module(_ncsg_bench evaluator)

# C++ unit tests
foreach(t predicates tessellate implicit_expansion dd_ball csg_tree)
  add_executable(ncsg_test_${t} tests/test_${t}.cpp)
  target_link_libraries(ncsg_test_${t} PRIVATE ncsg_core)
  add_test(NAME ncsg_${t} COMMAND ncsg_test_${t})
endforeach()
