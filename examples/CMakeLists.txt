# Built inside the cffdi tree, or on its own against an installed cffdi:
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=<prefix>
if(NOT TARGET cffdi::core)
  cmake_minimum_required(VERSION 3.18)
  project(cffdi_examples LANGUAGES CXX)
  find_package(cffdi REQUIRED)
endif()

add_executable(closed_loop closed_loop.cpp)
target_link_libraries(closed_loop PRIVATE cffdi::core)
if(TARGET cffdi_options)
  target_link_libraries(closed_loop PRIVATE cffdi_options)
endif()
