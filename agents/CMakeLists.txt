# agents/: the paper's message format now; the bus and the eight agents later.
linework_add_module(agents
  SOURCES
    src/message.cpp
  PUBLIC_DEPS linework::models)
