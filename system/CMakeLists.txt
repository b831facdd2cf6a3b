# system/: the controller assembled: the eight agents (one class per file in src/agents/),
# the AgentHost that runs them on the hardware seam, the system configuration
# (system.yaml), the recording, and the task run with its report and pictures
# (`linework run`, `linework agent`). Builds without the simulator (sim_system/ adds it).
linework_add_module(system
  SOURCES
    src/agents/agent_dbs.cpp
    src/agents/messages.cpp
    src/agents/task_planner_agent.cpp
    src/agents/teaching_editor_agent.cpp
    src/agents/motion_planner_agent.cpp
    src/agents/arm_controller_agent.cpp
    src/agents/vehicle_controller_agent.cpp
    src/agents/vision_system_agent.cpp
    src/agents/cg_display_agent.cpp
    src/agent_host.cpp
    src/run_recorder.cpp
    src/replay_hardware.cpp
    src/report.cpp
    src/config.cpp
    src/run.cpp
    src/run_report_page.cpp
    src/scenario.cpp
    src/pictures.cpp
  PUBLIC_DEPS linework::models linework::tasks linework::agents
  PRIVATE_DEPS linework::servo linework::vision linework::calibration linework::datasets
               linework::report
               yaml-cpp nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
