# penumbra: exact shadows from polygonal area lights (Drettakis & Fiume 1994, and beyond).
cmake_minimum_required(VERSION 3.25)
project(penumbra LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# ccache, when installed, makes rebuilds of several checkouts cheap (CGAL headers dominate).
find_program(PENUMBRA_CCACHE ccache)
if(PENUMBRA_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PENUMBRA_CCACHE})
endif()

option(PENUMBRA_ASAN "Build with AddressSanitizer and UBSan" OFF)
option(PENUMBRA_BUILD_BENCH "Build Google Benchmark programs" ON)

# Dependencies: Debian packages only (scripts/setup.sh installs them); nothing is fetched.
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CGAL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(Threads REQUIRED)
# SLEEF (libsleef-dev): vectorised atan2 within 1 ulp for Eq. 1 per pixel sample.
find_path(SLEEF_INCLUDE_DIR sleef.h REQUIRED)
find_library(SLEEF_LIBRARY sleef REQUIRED)

add_library(penumbra_warnings INTERFACE)
target_compile_options(penumbra_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

add_library(penumbra_sanitizers INTERFACE)
if(PENUMBRA_ASAN)
  # vptr is off: UBSan's dynamic-type check reports false downcasts inside CGAL's arrangement code.
  target_compile_options(penumbra_sanitizers INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer)
  target_link_options(penumbra_sanitizers INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# The whole system is one library; folders under src/ follow the pipeline
# (geometry -> scene -> events -> mesh -> backprojection -> render), with io/ and cli/ at the edges.
file(GLOB_RECURSE PENUMBRA_SOURCES CONFIGURE_DEPENDS src/*.cpp)
list(FILTER PENUMBRA_SOURCES EXCLUDE REGEX ".*/src/cli/main\\.cpp$")
add_library(penumbra_lib STATIC ${PENUMBRA_SOURCES})
target_include_directories(penumbra_lib PUBLIC src /usr/include/stb PRIVATE ${SLEEF_INCLUDE_DIR})
target_link_libraries(penumbra_lib
  PUBLIC Eigen3::Eigen CGAL::CGAL TBB::tbb nlohmann_json::nlohmann_json
         embree OpenEXR::OpenEXR tinyobjloader::tinyobjloader Threads::Threads
         penumbra_sanitizers
  PRIVATE penumbra_warnings ${SLEEF_LIBRARY})
# CGAL's exact kernels need correct rounding.
target_compile_options(penumbra_lib PUBLIC -frounding-math)
# The static filters of the exact predicates bound the error of separately rounded products: a
# fused multiply-add would break the bound (geometry/predicates.h).
set_source_files_properties(src/geometry/predicates.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# Eq. 1's edge sum in AVX2, called only where the CPU has it (backprojection/eq1_terms.h); no
# contraction, so it rounds as the SSE2 path does.
set_source_files_properties(src/backprojection/eq1_terms_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")

add_executable(penumbra src/cli/main.cpp)
target_link_libraries(penumbra PRIVATE penumbra_lib penumbra_warnings)

# The HTML viewer's script (viewer/: three.js bundled by esbuild), next to the binary where
# `bake --html` looks for it. Needs node and `npm ci` in viewer/ (scripts/setup.sh); without them
# the rest builds and `bake --html` says what is missing.
find_program(PENUMBRA_NODE node)
set(PENUMBRA_VIEWER_READY OFF)
if(PENUMBRA_NODE AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/node_modules/esbuild AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/node_modules/three)
  set(PENUMBRA_VIEWER_READY ON)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/viewer/penumbra-viewer.js
    COMMAND ${PENUMBRA_NODE} ${CMAKE_SOURCE_DIR}/viewer/build.mjs ${CMAKE_BINARY_DIR}/viewer/penumbra-viewer.js
    DEPENDS ${CMAKE_SOURCE_DIR}/viewer/src/viewer.js ${CMAKE_SOURCE_DIR}/viewer/build.mjs ${CMAKE_SOURCE_DIR}/viewer/package-lock.json
    COMMENT "bundling the viewer (three.js) with esbuild")
  add_custom_target(penumbra_viewer ALL DEPENDS ${CMAKE_BINARY_DIR}/viewer/penumbra-viewer.js)
endif()

enable_testing()
find_package(GTest REQUIRED)
file(GLOB_RECURSE PENUMBRA_TESTS CONFIGURE_DEPENDS tests/*.cpp)
add_executable(penumbra_tests ${PENUMBRA_TESTS})
target_link_libraries(penumbra_tests PRIVATE penumbra_lib GTest::gtest GTest::gtest_main penumbra_warnings)
target_include_directories(penumbra_tests PRIVATE tests)
# Paths go into one file only, so the other test files compile the same in every checkout.
set_source_files_properties(tests/test_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "PENUMBRA_SHARED_DIR=\"${CMAKE_SOURCE_DIR}/../shared\";PENUMBRA_BINARY=\"$<TARGET_FILE:penumbra>\";PENUMBRA_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")
add_dependencies(penumbra_tests penumbra)
# The bake read by the Khronos glTF validator and the viewer's screenshot in headless Chromium
# (viewer/test/): they skip (code 77, with the reason) where node, the npm packages or chromium
# are missing.
if(PENUMBRA_VIEWER_READY)
  foreach(t gltf_validator viewer_screenshot)
    add_test(NAME viewer/${t} COMMAND ${PENUMBRA_NODE} ${CMAKE_SOURCE_DIR}/viewer/test/${t}.test.mjs)
    set_tests_properties(viewer/${t} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
      ENVIRONMENT "PENUMBRA_BINARY=$<TARGET_FILE:penumbra>;PENUMBRA_VIEWER=${CMAKE_BINARY_DIR}/viewer/penumbra-viewer.js")
  endforeach()
else()
  add_test(NAME viewer/skipped COMMAND sh -c "echo 'SKIP: viewer tests need node and npm ci in viewer/ (scripts/setup.sh)'; exit 77")
  set_tests_properties(viewer/skipped PROPERTIES SKIP_RETURN_CODE 77)
endif()
# No #include in src/ goes up the layer DAG (docs/ARCHITECTURE.md); the second test shows the
# check fails on a fixture whose geometry/ includes scene/.
add_test(NAME layers/src COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}/src -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
add_test(NAME layers/catches_upward_include
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}/tests/data/layers-up -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layers/catches_upward_include PROPERTIES PASS_REGULAR_EXPRESSION "geometry may not include scene")
include(GoogleTest)
gtest_discover_tests(penumbra_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)

if(PENUMBRA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB PENUMBRA_BENCHES CONFIGURE_DEPENDS bench/*.cpp)
  foreach(b ${PENUMBRA_BENCHES})
    get_filename_component(name ${b} NAME_WE)
    add_executable(${name} ${b})
    target_link_libraries(${name} PRIVATE penumbra_lib benchmark::benchmark)
  endforeach()
endif()
