include(GNUInstallDirs)

add_library(cffdi_core STATIC
  src/geometry.cpp
  src/camera.cpp
  src/dynamics.cpp
  src/control.cpp
  src/landmarks.cpp
  src/raycast.cpp
  src/faults.cpp
  src/image_effects.cpp
  src/detection.cpp
  src/corners.cpp
  src/association.cpp
  src/pnp.cpp
  src/ekf.cpp
  src/reliability.cpp
  src/pipeline.cpp
  src/counterfactual.cpp
  src/density.cpp
  src/information.cpp
  src/fdi.cpp
  src/diagnoser.cpp
  src/planner.cpp
)
add_library(cffdi::core ALIAS cffdi_core)
set_target_properties(cffdi_core PROPERTIES EXPORT_NAME core OUTPUT_NAME cffdi)
target_include_directories(cffdi_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Embree stays out of the public headers (raycast.h hides its types), so it links privately; a
# static library still passes it on to the final link, which is why the package config finds it.
target_link_libraries(cffdi_core
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres
  PRIVATE embree $<BUILD_INTERFACE:cffdi_options>)
target_compile_features(cffdi_core PUBLIC cxx_std_17)

# The C++ package (find_package(cffdi) / cffdi::core) is for C++ users, in the install
# component `cpp`; a Python wheel installs only the component `python` (pyproject.toml), the
# extension module, which links the library statically. The editable build's tree installs the
# package too (cmake --install BUILD --component cpp), so a checkout builds the library once.
include(CMakePackageConfigHelpers)
install(TARGETS cffdi_core EXPORT cffdiTargets COMPONENT cpp
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/cffdi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT cpp)
install(EXPORT cffdiTargets NAMESPACE cffdi::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cffdi COMPONENT cpp)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cffdiConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cffdiConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cffdi)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cffdiConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cffdiConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/cffdiConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cffdi COMPONENT cpp)
