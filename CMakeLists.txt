# Workspace entry point: the repository root is the catkin workspace and the packages live in src/.
# `make build` runs: cmake -S . -B build -DCATKIN_DEVEL_PREFIX=devel -DPYTHON_EXECUTABLE=.venv/bin/python
cmake_minimum_required(VERSION 3.10)
if(NOT EXISTS "${CMAKE_SOURCE_DIR}/build/CATKIN_IGNORE")
  file(WRITE "${CMAKE_SOURCE_DIR}/build/CATKIN_IGNORE" "")
endif()
include(/usr/share/catkin/cmake/toplevel.cmake)
