# Three plugins in plain C, built against an installed vmfer (README.md):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<vmfer prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(c-templates LANGUAGES C)
# The headers are C11; so are the templates, without compiler extensions.
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
# abi: the C headers alone, no C++ SDK and no network core.
find_package(vmfer 1.0 REQUIRED COMPONENTS abi)
# ABI_ONLY: linked against vmfer::abi, not the C++ SDK. A plugin that calls
# <math.h> functions such as sqrt() or exp() adds LIBRARIES m.
vmfer_add_plugin(c-point SOURCES env.c ABI_ONLY)
vmfer_add_plugin(c-uniform SOURCES sampler.c ABI_ONLY)
vmfer_add_plugin(c-random SOURCES algorithm.c ABI_ONLY)
