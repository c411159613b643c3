cmake_minimum_required(VERSION 3.18)
project(cffdi VERSION 0.1.0 LANGUAGES CXX)

option(CFFDI_BUILD_PYTHON "Build the pybind11 module cffdi._core" ON)
option(CFFDI_BUILD_TESTS "Build the GoogleTest tests run by ctest" OFF)
option(CFFDI_BUILD_EXAMPLES "Build the C++ examples" ON)
option(CFFDI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d calib3d video)
find_package(Ceres 2 REQUIRED)
find_package(embree 3 REQUIRED)

# Warnings and sanitizers apply to cffdi's own targets only, never to the dependencies.
add_library(cffdi_options INTERFACE)
target_compile_options(cffdi_options INTERFACE -Wall -Wextra -Wpedantic)
if(CFFDI_SANITIZE)
  target_compile_options(cffdi_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(cffdi_options INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(cpp)

if(CFFDI_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(CFFDI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(CFFDI_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
