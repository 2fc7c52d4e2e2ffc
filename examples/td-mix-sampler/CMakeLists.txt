# A prioritised replay sampler built against an installed vmfer (README.md):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<vmfer prefix> -DCMAKE_BUILD_TYPE=Release
#   cmake --build build
cmake_minimum_required(VERSION 3.25)
project(td-mix-sampler LANGUAGES CXX)
find_package(vmfer 1.0 REQUIRED)
vmfer_add_plugin(td-mix SOURCES td_mix.cpp)
