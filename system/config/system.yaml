# system.yaml: how the agents of Linework find each other when they run as several
# processes (`linework agent NAME[,NAME...] --config system.yaml`), and what they run on.
# Reader: system/src/config.cpp (SystemConfig::load); unknown keys are errors.
#
# Process layout (an example on one machine):
#   linework agent TaskPlanner,MotionPlanner,TaskTeachingEditor --config system.yaml
#   linework agent ArmController,VehicleController,VisionSystem,CGDisplay --config system.yaml
#   linework send 'Man-machineInterface/TaskInstruction/InsertBolt' --config system.yaml
# - The process that hosts the TaskPlanner binds the broker (the other processes connect).
# - The hardware (in simulation the World and the cameras) lives in the process that hosts
#   the ArmController; VehicleController, VisionSystem and CGDisplay drive the same hardware
#   and must be in that process too.
# - The Man-machine interface is `linework send` / `linework mmi`, not an agent process.
format: linework-system
version: 1
description: Default Linework system on loopback TCP, default robot and scene in simulation.

robot: models/robots/lw6_boom/robot.yaml
scene: models/scenes/pole_crossarm/environment.yaml
task_db: tasks/sheets          # the Task knowledge DB (TaskOrder_<Task>.txt)
# plugins: [build/tests/tasks/libtest_plugin.so]

bus:
  transport: tcp               # tcp (several processes) or inproc (one process)
  host: 127.0.0.1              # loopback by default; another address for several machines
  first_port: 47810            # commands, state in, state out: 47810, 47811, 47812
  heartbeat_period_s: 0.25     # a silent agent is lost after heartbeat_misses periods
  heartbeat_misses: 3
  # curve:                     # optional ZeroMQ CURVE (keys: Z85, 40 characters each)
  #   server_public_key: ...   # every process
  #   server_secret_key: ...   # the broker's process
  #   client_public_key: ...   # this process's pair
  #   client_secret_key: ...

hardware: sim                  # sim (the simulation) or replay:DIR (a recording of `run --record`)
bolt_features: hardware        # MoveVF's bolt points: hardware (simulation: projected truth) or images

simulation:
  perturbation: sim/perturbations/default.yaml   # the truth; "" for the nominal models
  seed: 1
  realtime: false              # pace the simulation to the wall clock

out: linework-out              # pictures, servo data of the hardware process
pictures: true
startup_wait_s: 10             # the TaskPlanner waits this long for a task's agents
