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

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(TBB REQUIRED)
# Debian ships OpenVDB's find module, not a package config.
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
