find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  arguments.cpp
  module.cpp
  bind_geometry.cpp
  bind_camera.cpp
  bind_dynamics.cpp
  bind_landmarks.cpp
  bind_raycast.cpp
  bind_faults.cpp
  bind_image_effects.cpp
  bind_detection.cpp
  bind_corners.cpp
  bind_association.cpp
  bind_pnp.cpp
  bind_ekf.cpp
  bind_reliability.cpp
  bind_pipeline.cpp
  bind_counterfactual.cpp
  bind_density.cpp
  bind_information.cpp
  bind_fdi.cpp
  bind_diagnoser.cpp
  bind_planner.cpp
)
target_link_libraries(_core PRIVATE cffdi::core cffdi_options)
install(TARGETS _core DESTINATION cffdi COMPONENT python)
