# system/: the controller assembled: the simulated hardware backend, the eight agents'
# handler tables, the system configuration (system.yaml), and the task run with its
# report and pictures (`linework run`, `linework agent`).
linework_add_module(system
  SOURCES
    src/backend.cpp
    src/agents.cpp
    src/report.cpp
    src/config.cpp
    src/run.cpp
    src/pictures.cpp
  PUBLIC_DEPS linework::models linework::tasks linework::agents
  PRIVATE_DEPS linework::sim linework::servo linework::vision linework::calibration linework::datasets
               yaml-cpp nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
