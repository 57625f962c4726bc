# The kigumi baseline (added by ../CMakeLists.txt once CGAL, GMP and MPFR are found): the
# nanobind module `baselines._kigumi` (kigumi is header-only C++20 on
# CGAL). It compiles against what baselines/cgal/kigumi/prepare.sh put in KIGUMI_PREPARED (make
# build runs it): kigumi's headers patched for CGAL 5.5, and Boost 1.81 + fast_float headers
# unpacked privately, searched before the system's Boost 1.74 for this module only. Without
# them the module is skipped with a warning and the Python evaluator reports itself
# unavailable. Its own target: about 100 s and 1.5 GB to compile, redone only when its
# sources change.
set(KIGUMI_PREPARED "${PROJECT_BINARY_DIR}/kigumi" CACHE PATH
    "folder prepared by baselines/cgal/kigumi/prepare.sh (patched kigumi headers, Boost 1.81)")

if(NOT EXISTS "${KIGUMI_PREPARED}/ready")
  set(_why "run `make build` (baselines/cgal/kigumi/prepare.sh) first")
  if(EXISTS "${KIGUMI_PREPARED}/why")
    file(READ "${KIGUMI_PREPARED}/why" _why)
    string(STRIP "${_why}" _why)
  endif()
  message(WARNING "csgbench: the kigumi baseline is not built: ${_why}")
  return()
endif()
file(READ "${KIGUMI_PREPARED}/version" _kigumi_version)
string(STRIP "${_kigumi_version}" _kigumi_version)

nanobind_add_module(_kigumi NB_STATIC module.cpp ../program.cpp)
# Order matters: the patched kigumi headers and Boost 1.81 come before /usr/include.
target_include_directories(_kigumi BEFORE PRIVATE
  "${KIGUMI_PREPARED}/include" "${KIGUMI_PREPARED}/deps/usr/include")
target_include_directories(_kigumi SYSTEM PRIVATE
  ${CSGBENCH_CGAL_INCLUDE_DIR} ${CSGBENCH_GMP_INCLUDE_DIR} ${CSGBENCH_MPFR_INCLUDE_DIR})
target_link_libraries(_kigumi PRIVATE ${CSGBENCH_MPFR_LIBRARY} ${CSGBENCH_GMP_LIBRARY})
target_compile_features(_kigumi PRIVATE cxx_std_20)
set_target_properties(_kigumi PROPERTIES CXX_STANDARD 20)
target_compile_definitions(_kigumi PRIVATE CSGBENCH_KIGUMI_VERSION="${_kigumi_version}")
find_package(Threads REQUIRED)
target_link_libraries(_kigumi PRIVATE Threads::Threads)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # g++ 12 rejects kigumi's `using X = X<...>` alias declarations ("changes meaning");
  # -fpermissive accepts them. CGAL's interval arithmetic needs -frounding-math.
  target_compile_options(_kigumi PRIVATE -fpermissive -frounding-math -w)
endif()
csgbench_python_module(_kigumi baselines)
