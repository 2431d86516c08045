# libFuzzer targets (clang only), a project of its own so the main build stays on g++:
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
# scripts/fuzz.sh does this and runs a target. The targets link only the input-facing part of
# the library (scene files, the builder, geometry, the receiver mesh), instrumented for
# coverage with AddressSanitizer and UBSan.
cmake_minimum_required(VERSION 3.25)
project(penumbra_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
find_program(PENUMBRA_CCACHE ccache)
if(PENUMBRA_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PENUMBRA_CCACHE})
endif()

find_package(CGAL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)

set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
# vptr is off as in the main ASan build (false downcast reports inside CGAL).
set(SAN -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

file(GLOB FUZZ_LIB_SOURCES CONFIGURE_DEPENDS
  ${ROOT}/src/geometry/*.cpp ${ROOT}/src/scene/*.cpp ${ROOT}/src/mesh/*.cpp
  ${ROOT}/src/io/scene_json.cpp ${ROOT}/src/io/scene_loader.cpp ${ROOT}/src/io/scene_obj.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tinyobj_impl.cpp)
list(FILTER FUZZ_LIB_SOURCES EXCLUDE REGEX ".*/src/mesh/svg\\.cpp$")  # needs the image writers
add_library(penumbra_fuzz_lib STATIC ${FUZZ_LIB_SOURCES})
target_include_directories(penumbra_fuzz_lib PUBLIC ${ROOT}/src)
target_link_libraries(penumbra_fuzz_lib PUBLIC Eigen3::Eigen CGAL::CGAL nlohmann_json::nlohmann_json)
target_compile_options(penumbra_fuzz_lib PUBLIC -frounding-math ${SAN} -fsanitize=fuzzer-no-link)
target_link_options(penumbra_fuzz_lib PUBLIC ${SAN})

# fuzz_mesh needs the receiver mesh and geometry only: a library of its own, so that its build
# is short and libFuzzer's scan of the coverage counters after every execution covers only
# that code.
file(GLOB FUZZ_MESH_SOURCES CONFIGURE_DEPENDS ${ROOT}/src/geometry/*.cpp ${ROOT}/src/mesh/*.cpp)
list(FILTER FUZZ_MESH_SOURCES EXCLUDE REGEX ".*/src/mesh/svg\\.cpp$")
add_library(penumbra_fuzz_mesh_lib STATIC ${FUZZ_MESH_SOURCES})
target_include_directories(penumbra_fuzz_mesh_lib PUBLIC ${ROOT}/src)
target_link_libraries(penumbra_fuzz_mesh_lib PUBLIC Eigen3::Eigen CGAL::CGAL)
# Its coverage has no comparison tracing (trace-cmp: a call before every integer comparison, a
# quarter of the run time, for guidance aimed at parsers' magic values; the mesh's input bytes
# are indices and fractions) and leaves out library functions (coverage_ignorelist.txt). From
# the same seeds the same number of executions then reach more of the full instrumentation's
# coverage in half the time (docs/BENCHMARKS.md, "Reliability", tenth session).
target_compile_options(penumbra_fuzz_mesh_lib PUBLIC -frounding-math ${SAN} -fsanitize=fuzzer-no-link
  -fno-sanitize-coverage=trace-cmp -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignorelist.txt)
target_link_options(penumbra_fuzz_mesh_lib PUBLIC ${SAN})

foreach(t fuzz_obj fuzz_json fuzz_mesh)
  add_executable(${t} ${t}.cpp)
  if(t STREQUAL fuzz_mesh)
    target_link_libraries(${t} PRIVATE penumbra_fuzz_mesh_lib)
  else()
    target_link_libraries(${t} PRIVATE penumbra_fuzz_lib)
  endif()
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
