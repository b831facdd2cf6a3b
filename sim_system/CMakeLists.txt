# sim_system/: the controller (system/) on the simulation (sim/): the simulated hardware
# behind the seam (models/hardware/) and the truth observer that scores a run. The only
# module that joins the two; built with LINEWORK_WITH_SIM.
linework_add_module(sim_system
  SOURCES
    src/sim_hardware.cpp
    src/sim_devices.cpp
    src/sim_scene_renderer.cpp
    src/truth_observer.cpp
  PUBLIC_DEPS linework::system linework::models linework::tasks
  PRIVATE_DEPS linework::sim linework::vision linework::datasets)
