cmake_minimum_required(VERSION 3.18...3.31)
project(light_transfer VERSION 0.1.0 LANGUAGES CXX)

# The version string lives here only; the module and the add-on read it from the build.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LIGHT_TRANSFER_BUILD_TESTS "Build the GoogleTest suite" ON)
# The checking build, in a build folder of its own (./run.sh: build-asan); the normal build's
# flags (shared with the wheels through ccache) do not change.
option(LIGHT_TRANSFER_SANITIZE "Build everything with AddressSanitizer + UBSan" OFF)
option(LIGHT_TRANSFER_FUZZ "Also build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)
if(LIGHT_TRANSFER_SANITIZE OR LIGHT_TRANSFER_FUZZ)
  # Every UBSan report is an error; frame pointers give whole stacks in the reports.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LIGHT_TRANSFER_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LIGHT_TRANSFER_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage counters in every project object; the harnesses link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# The module is loaded into Blender's process, which has its own OpenVDB, TBB, Boost...: nothing
# but its init function is exported (native/CMakeLists.txt also hides the static libraries').
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# CGAL's exact fallback of the filtered predicates (the only exact arithmetic the Epick kernel
# needs) uses Boost.Multiprecision, header-only, instead of GMP/MPFR: the module then needs
# neither shared library. Exact predicates answer the same with either number type.
set(CGAL_DISABLE_GMP ON CACHE BOOL "CGAL without GMP/MPFR (Boost.Multiprecision instead)")
find_package(CGAL REQUIRED)
find_package(TBB REQUIRED)
# OpenVDB: the static, blosc-free core that scripts/build_openvdb.sh makes, when OpenVDB_ROOT
# names it (./run.sh and the wheel build do); otherwise Debian's shared libopenvdb (which then
# brings blosc, log4cplus, Imath, Boost.Iostreams... along). Both install a find module only.
if(OpenVDB_ROOT)
  list(PREPEND CMAKE_MODULE_PATH "${OpenVDB_ROOT}/lib/cmake/OpenVDB")
  set(OPENVDB_USE_STATIC_LIBS ON)
  find_package(ZLIB REQUIRED)
endif()
list(APPEND CMAKE_MODULE_PATH "/usr/lib/x86_64-linux-gnu/cmake/OpenVDB" "/usr/lib/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
find_package(Boost REQUIRED)
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

add_subdirectory(native)

if(LIGHT_TRANSFER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(LIGHT_TRANSFER_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(LIGHT_TRANSFER_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # The objects that include OpenVDB (and so TBB's concurrent_hash_map): see the list's comment.
  set_source_files_properties(native/voxel_shell.cpp native/detail/voxel_raster.cpp DIRECTORY native PROPERTIES
    COMPILE_OPTIONS "-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/tests/fuzz/ubsan_ignorelist.txt")
endif()
