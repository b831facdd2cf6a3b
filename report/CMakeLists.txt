# report/: the self-contained HTML report of a job (report.html beside report.json):
# one page writer for every command (`linework eval`, `linework run`, ...).
# yaml-cpp (private) only for its Base64 encoder (yaml-cpp/binary.h).
linework_add_module(report
  SOURCES
    src/html_page.cpp
  PRIVATE_DEPS linework::models yaml-cpp)
