find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  arguments.cpp
  module.cpp
  bind_backend.cpp
  bind_camera.cpp
  bind_counterfactual.cpp
  bind_density.cpp
  bind_diagnoser.cpp
  bind_dynamics.cpp
  bind_faults.cpp
  bind_fdi.cpp
  bind_frontend.cpp
  bind_geometry.cpp
  bind_image_frontend.cpp
  bind_pipeline.cpp
  bind_planner.cpp
  bind_raycast.cpp
  bind_reliability.cpp
)
target_link_libraries(_core PRIVATE cffdi::core cffdi_options)
install(TARGETS _core DESTINATION cffdi)
