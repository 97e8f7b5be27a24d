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
option(COMPASSCAL_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

# ---- the sanitizer build (scripts/sanitize: build-asan/ with clang): every
# target instrumented; with the fuzzers, the library also carries libFuzzer's
# coverage instrumentation (fuzzer-no-link), so one build serves the whole
# test suite under ASan + UBSan and every fuzz target.
if(COMPASSCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  if(COMPASSCAL_BUILD_FUZZERS)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

# ---- dependencies: all from Debian's packages (scripts/bootstrap installs them)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)  # summary.json, the batch index (header-only)
find_package(PkgConfig REQUIRED)
pkg_check_modules(NETCDFCXX REQUIRED IMPORTED_TARGET netcdf-cxx4)
pkg_check_modules(NETCDFC REQUIRED IMPORTED_TARGET netcdf)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# figures (src/report/figures_plplot.cpp, the only PLplot translation unit);
# the PNG/SVG output needs the cairo driver (plplot-driver-cairo) at run time
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)  # (beneath netCDF) its per-thread error printing
find_package(ZLIB REQUIRED)  # (a matio dependency) to verify compressed MAT data
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_package(CLI11 QUIET CONFIG)

set(COMPASSCAL_WARNINGS -Wall -Wextra)

# ---- the library: one static target per layer, each linking only the layers
# below it (docs/design.md §7): core < io < reduce < solvers < simulate <
# report < app < cli.  Each globs its own folder, so that each concept lives in
# one .cpp; scripts/check-layers (a CTest test) refuses an include of a higher
# layer.  Ceres is confined to solvers/joint/.
set(COMPASSCAL_LAYERS core io reduce solvers simulate report app)
function(compasscal_layer NAME)
  cmake_parse_arguments(L "" "" "SOURCES;BELOW;PRIVATE_DEPS" ${ARGN})
  add_library(compasscal_${NAME} STATIC ${L_SOURCES})
  add_library(compasscal::${NAME} ALIAS compasscal_${NAME})
  target_include_directories(compasscal_${NAME} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_compile_options(compasscal_${NAME} PRIVATE ${COMPASSCAL_WARNINGS})
  target_compile_definitions(compasscal_${NAME} PRIVATE
    COMPASSCAL_VERSION="${PROJECT_VERSION}")
  foreach(below IN LISTS L_BELOW)
    target_link_libraries(compasscal_${NAME} PUBLIC compasscal_${below})
  endforeach()
  if(L_PRIVATE_DEPS)
    target_link_libraries(compasscal_${NAME} PRIVATE ${L_PRIVATE_DEPS})
  endif()
  set_target_properties(compasscal_${NAME} PROPERTIES EXPORT_NAME ${NAME})
endfunction()
macro(compasscal_sources VAR)
  file(GLOB ${VAR} CONFIGURE_DEPENDS ${ARGN})
endmacro()

compasscal_sources(SRC_CORE ${CMAKE_SOURCE_DIR}/src/core/*.cpp)
compasscal_layer(core SOURCES ${SRC_CORE})
target_include_directories(compasscal_core PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(compasscal_core PRIVATE ${GeographicLib_LIBRARIES})

compasscal_sources(SRC_IO ${CMAKE_SOURCE_DIR}/src/io/*.cpp)
compasscal_layer(io SOURCES ${SRC_IO} BELOW core PRIVATE_DEPS
  yaml-cpp PkgConfig::NETCDFCXX PkgConfig::NETCDFC PkgConfig::MATIO ZLIB::ZLIB PkgConfig::HDF5)
target_include_directories(compasscal_io PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(compasscal_io PRIVATE ${GeographicLib_LIBRARIES})

compasscal_sources(SRC_REDUCE ${CMAKE_SOURCE_DIR}/src/reduce/*.cpp)
compasscal_layer(reduce SOURCES ${SRC_REDUCE} BELOW io PRIVATE_DEPS Eigen3::Eigen)

compasscal_sources(SRC_SOLVERS ${CMAKE_SOURCE_DIR}/solvers/*.cpp ${CMAKE_SOURCE_DIR}/solvers/joint/*.cpp)
compasscal_layer(solvers SOURCES ${SRC_SOLVERS} BELOW reduce PRIVATE_DEPS Eigen3::Eigen Ceres::ceres)

compasscal_sources(SRC_SIMULATE ${CMAKE_SOURCE_DIR}/src/simulate/*.cpp)
compasscal_layer(simulate SOURCES ${SRC_SIMULATE} BELOW solvers PRIVATE_DEPS yaml-cpp)
target_include_directories(compasscal_simulate PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(compasscal_simulate PRIVATE ${GeographicLib_LIBRARIES})

compasscal_sources(SRC_REPORT ${CMAKE_SOURCE_DIR}/src/report/*.cpp)
# figures: PLplot in src/report/figures_plplot.cpp only
compasscal_layer(report SOURCES ${SRC_REPORT} BELOW simulate PRIVATE_DEPS
  PkgConfig::NETCDFCXX PkgConfig::NETCDFC PkgConfig::PLPLOT Eigen3::Eigen
  $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

compasscal_sources(SRC_APP ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
compasscal_layer(app SOURCES ${SRC_APP} BELOW report PRIVATE_DEPS
  yaml-cpp PkgConfig::NETCDFCXX PkgConfig::NETCDFC
  $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The whole library as one name, for the tests, benchmarks and consumers.
add_library(compasscal_library INTERFACE)
target_link_libraries(compasscal_library INTERFACE compasscal_app)
set_target_properties(compasscal_library PROPERTIES EXPORT_NAME compasscal)
add_library(compasscal::compasscal ALIAS compasscal_library)
set(COMPASSCAL_LIBS compasscal_library)

# ---- the command-line program
file(GLOB COMPASSCAL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(compasscal ${COMPASSCAL_CLI_SOURCES})
target_compile_options(compasscal PRIVATE ${COMPASSCAL_WARNINGS})
target_link_libraries(compasscal PRIVATE ${COMPASSCAL_LIBS})
if(TARGET CLI11::CLI11)
  target_link_libraries(compasscal PRIVATE CLI11::CLI11)
endif()
# compasscal --version: the project version and the git commit the binary
# was built from, read at every build (a header rewritten only when the
# commit changed; "unknown" outside a git checkout). Until 2026-12-25 it
# was read at configure time, so a rebuild after new commits named an old one.
set(COMPASSCAL_GIT_COMMIT_HEADER ${CMAKE_BINARY_DIR}/generated/compasscal_git_commit.h)
add_custom_target(compasscal_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${COMPASSCAL_GIT_COMMIT_HEADER}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${COMPASSCAL_GIT_COMMIT_HEADER}
  COMMENT "" VERBATIM)
add_dependencies(compasscal compasscal_git_commit)
target_include_directories(compasscal PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_compile_definitions(compasscal PRIVATE COMPASSCAL_VERSION="${PROJECT_VERSION}")

# ---- install: the layer libraries, the headers, a CMake package config
# (find_package(compasscal) gives compasscal::compasscal) and the CLI.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
foreach(layer IN LISTS COMPASSCAL_LAYERS)
  list(APPEND COMPASSCAL_INSTALL_TARGETS compasscal_${layer})
endforeach()
install(TARGETS ${COMPASSCAL_INSTALL_TARGETS} compasscal_library EXPORT compasscalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS compasscal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${CMAKE_SOURCE_DIR}/docs/compasscal.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/compasscal
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT compasscalTargets NAMESPACE compasscal::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compasscal)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/compasscalConfig.cmake.in
  ${CMAKE_BINARY_DIR}/compasscalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compasscal)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/compasscalConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/compasscalConfig.cmake
  ${CMAKE_BINARY_DIR}/compasscalConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/compasscal)

# ---- tests: one GoogleTest binary (one link on a 2-core machine)
if(COMPASSCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB COMPASSCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(compasscal_tests ${COMPASSCAL_TEST_SOURCES})
  target_compile_options(compasscal_tests PRIVATE ${COMPASSCAL_WARNINGS})
  target_link_libraries(compasscal_tests PRIVATE ${COMPASSCAL_LIBS} Eigen3::Eigen GTest::gtest GTest::gtest_main
    yaml-cpp PkgConfig::NETCDFCXX PkgConfig::NETCDFC PkgConfig::MATIO ${GeographicLib_LIBRARIES})
  target_include_directories(compasscal_tests PRIVATE ${GeographicLib_INCLUDE_DIRS})
  target_compile_definitions(compasscal_tests PRIVATE
    COMPASSCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    COMPASSCAL_BINARY="$<TARGET_FILE:compasscal>")
  add_dependencies(compasscal_tests compasscal)
  include(GoogleTest)
  add_test(NAME Layers.NoIncludeOfAHigherLayer
    COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-layers)
  # clang-tidy's readability-function-size at 120 lines over the library, the
  # CLI and the benchmarks (issue 11); skipped where clang-tidy is absent
  add_test(NAME Style.NoFunctionOver120Lines
    COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-function-size ${CMAKE_BINARY_DIR})
  set_tests_properties(Style.NoFunctionOver120Lines PROPERTIES SKIP_RETURN_CODE 2)
  if(NOT COMPASSCAL_SANITIZE)  # the consumer is built without the sanitizers
    add_test(NAME Install.ConsumerBuildsAgainstInstalledTree
      COMMAND ${CMAKE_SOURCE_DIR}/tests/install_consumer.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  endif()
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
  foreach(tool ladcp_only)  # the LADCP-only calibration beside the SADCP-based one
    add_executable(${tool} ${CMAKE_SOURCE_DIR}/benchmarks/${tool}.cpp)
    target_compile_options(${tool} PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(${tool} PRIVATE ${COMPASSCAL_LIBS})
  endforeach()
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
  if(EXISTS ${CMAKE_SOURCE_DIR}/benchmarks/card_study.cpp)
    add_executable(card_study ${CMAKE_SOURCE_DIR}/benchmarks/card_study.cpp)
    target_compile_options(card_study PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(card_study PRIVATE ${COMPASSCAL_LIBS})
  endif()
endif()

# ---- libFuzzer targets (clang only; scripts/sanitize builds them in
# build-asan/ beside the sanitized test suite and runs each for a while).
# Each reads one input format from memory through the library's own reader.
if(COMPASSCAL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "COMPASSCAL_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  if(NOT COMPASSCAL_SANITIZE)
    message(FATAL_ERROR "COMPASSCAL_BUILD_FUZZERS needs COMPASSCAL_SANITIZE=ON (scripts/sanitize)")
  endif()
  foreach(target pd0 cnv config ladcp_netcdf codas_netcdf sadcp_mat gps_csv summary_json)
    add_executable(fuzz_${target} ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_${target}.cpp)
    target_compile_options(fuzz_${target} PRIVATE ${COMPASSCAL_WARNINGS})
    target_link_libraries(fuzz_${target} PRIVATE ${COMPASSCAL_LIBS})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # classic-format seeds derived from the shared data at run time
  add_executable(fuzz_seeds ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_seeds.cpp)
  target_compile_options(fuzz_seeds PRIVATE ${COMPASSCAL_WARNINGS})
  target_link_libraries(fuzz_seeds PRIVATE ${COMPASSCAL_LIBS})
endif()
