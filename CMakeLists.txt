cmake_minimum_required(VERSION 3.16)
project(compasscal VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the tests and the demo run optimized code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COMPASSCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COMPASSCAL_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(COMPASSCAL_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

# ---- dependencies: all from Debian's packages (scripts/bootstrap installs them)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(NETCDFCXX REQUIRED IMPORTED_TARGET netcdf-cxx4)
pkg_check_modules(NETCDFC REQUIRED IMPORTED_TARGET netcdf)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(ZLIB REQUIRED)  # (a matio dependency) to verify compressed MAT data
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_package(CLI11 QUIET CONFIG)

set(COMPASSCAL_WARNINGS -Wall -Wextra)

# ---- the library without Ceres: conventions, readers, reduction, simulator,
# reports, and the paper's estimators.  Globbed by folder so that each concept
# lives in one .cpp; Ceres is confined to solvers/joint/.
file(GLOB COMPASSCAL_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/src/core/*.cpp
  ${CMAKE_SOURCE_DIR}/src/io/*.cpp
  ${CMAKE_SOURCE_DIR}/src/reduce/*.cpp
  ${CMAKE_SOURCE_DIR}/src/simulate/*.cpp
  ${CMAKE_SOURCE_DIR}/src/report/*.cpp
  ${CMAKE_SOURCE_DIR}/solvers/*.cpp)
add_library(compasscal_core STATIC ${COMPASSCAL_CORE_SOURCES})
target_include_directories(compasscal_core PUBLIC ${CMAKE_SOURCE_DIR}/include
  PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_compile_options(compasscal_core PRIVATE ${COMPASSCAL_WARNINGS})
target_compile_definitions(compasscal_core PUBLIC
  COMPASSCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(compasscal_core PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp PkgConfig::NETCDFCXX PkgConfig::NETCDFC PkgConfig::MATIO ZLIB::ZLIB
  ${GeographicLib_LIBRARIES})

# ---- the Ceres translation units (the joint fit)
file(GLOB COMPASSCAL_JOINT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/solvers/joint/*.cpp)
if(COMPASSCAL_JOINT_SOURCES)
  add_library(compasscal_joint STATIC ${COMPASSCAL_JOINT_SOURCES})
  target_compile_options(compasscal_joint PRIVATE ${COMPASSCAL_WARNINGS})
  target_link_libraries(compasscal_joint PUBLIC compasscal_core PRIVATE Ceres::ceres)
  set(COMPASSCAL_LIBS compasscal_joint compasscal_core)
else()
  set(COMPASSCAL_LIBS compasscal_core)
endif()

# ---- the wiring of a run (readers -> reduction -> solvers -> reports)
file(GLOB COMPASSCAL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_library(compasscal_app STATIC ${COMPASSCAL_APP_SOURCES})
target_compile_options(compasscal_app PRIVATE ${COMPASSCAL_WARNINGS})
target_link_libraries(compasscal_app PUBLIC ${COMPASSCAL_LIBS})
set(COMPASSCAL_LIBS compasscal_app ${COMPASSCAL_LIBS})

# ---- the command-line program
file(GLOB COMPASSCAL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(compasscal ${COMPASSCAL_CLI_SOURCES})
target_compile_options(compasscal PRIVATE ${COMPASSCAL_WARNINGS})
target_link_libraries(compasscal PRIVATE ${COMPASSCAL_LIBS})
if(TARGET CLI11::CLI11)
  target_link_libraries(compasscal PRIVATE CLI11::CLI11)
endif()

# ---- tests: one GoogleTest binary (one link on a 2-core machine)
if(COMPASSCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB COMPASSCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(compasscal_tests ${COMPASSCAL_TEST_SOURCES})
  target_compile_options(compasscal_tests PRIVATE ${COMPASSCAL_WARNINGS})
  target_link_libraries(compasscal_tests PRIVATE ${COMPASSCAL_LIBS} GTest::gtest GTest::gtest_main
    yaml-cpp PkgConfig::NETCDFCXX PkgConfig::NETCDFC PkgConfig::MATIO ${GeographicLib_LIBRARIES})
  target_include_directories(compasscal_tests PRIVATE ${GeographicLib_INCLUDE_DIRS})
  target_compile_definitions(compasscal_tests PRIVATE
    COMPASSCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    COMPASSCAL_BINARY="$<TARGET_FILE:compasscal>")
  add_dependencies(compasscal_tests compasscal)
  include(GoogleTest)
  gtest_discover_tests(compasscal_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# ---- benchmarks
if(COMPASSCAL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB COMPASSCAL_GBENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/benchmarks/bench_*.cpp)
  if(COMPASSCAL_GBENCH_SOURCES)
    add_executable(compasscal_benchmarks ${COMPASSCAL_GBENCH_SOURCES})
    target_compile_options(compasscal_benchmarks PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(compasscal_benchmarks PRIVATE ${COMPASSCAL_LIBS} benchmark::benchmark benchmark::benchmark_main)
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/benchmarks/grid_vs_joint.cpp)
    add_executable(grid_vs_joint ${CMAKE_SOURCE_DIR}/benchmarks/grid_vs_joint.cpp)
    target_compile_options(grid_vs_joint PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(grid_vs_joint PRIVATE ${COMPASSCAL_LIBS})
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/benchmarks/coverage_study.cpp)
    add_executable(coverage_study ${CMAKE_SOURCE_DIR}/benchmarks/coverage_study.cpp)
    target_compile_options(coverage_study PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(coverage_study PRIVATE ${COMPASSCAL_LIBS})
  endif()
endif()

# ---- libFuzzer targets (clang only; scripts/fuzz-pd0 configures build-fuzz/).
# Built from the PD0 and transform sources only, so no other library is linked.
if(COMPASSCAL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "COMPASSCAL_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_executable(fuzz_pd0
    ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_pd0.cpp
    ${CMAKE_SOURCE_DIR}/src/io/pd0_reader.cpp
    ${CMAKE_SOURCE_DIR}/src/io/rdi_transform.cpp
    ${CMAKE_SOURCE_DIR}/src/io/pd0_cast.cpp
    ${CMAKE_SOURCE_DIR}/src/reduce/pressure_depth.cpp
    ${CMAKE_SOURCE_DIR}/src/core/conventions.cpp)
  target_include_directories(fuzz_pd0 PRIVATE ${CMAKE_SOURCE_DIR}/include)
  target_compile_options(fuzz_pd0 PRIVATE ${COMPASSCAL_WARNINGS} -g -O1
    -fno-omit-frame-pointer -fsanitize=fuzzer,address)
  target_link_options(fuzz_pd0 PRIVATE -fsanitize=fuzzer,address)
endif()
