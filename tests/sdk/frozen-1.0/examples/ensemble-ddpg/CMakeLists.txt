# An algorithm built against an installed vmfer (README.md):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<vmfer prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(ensemble-ddpg LANGUAGES CXX)
find_package(vmfer 1.0 REQUIRED)
vmfer_add_plugin(ensemble-ddpg SOURCES ensemble_ddpg.cpp LIBRARIES vmfer::nn)
