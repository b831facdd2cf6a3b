# agents/: the paper's message format, the ZeroMQ bus (broker, links, heartbeats), the
# agent main loop; the eight agents later. ZeroMQ stays private.
linework_add_module(agents
  SOURCES
    src/message.cpp
    src/bus.cpp
    src/agent.cpp
    src/bus_dispatcher.cpp
    src/relay.cpp
  PUBLIC_DEPS linework::models linework::tasks
  PRIVATE_DEPS cppzmq)
