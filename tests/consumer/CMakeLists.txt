# SPDX-License-Identifier: Apache-2.0
# A project outside libcpc's tree that uses the installed package, exactly as
# the README's "Using libcpc from your project" says.
cmake_minimum_required(VERSION 3.16)
project(cpc_consumer LANGUAGES C CXX)
find_package(cpc 0.2 CONFIG REQUIRED)
add_executable(consumer_c consumer.c)
target_link_libraries(consumer_c PRIVATE cpc::cpc)
set_target_properties(consumer_c PROPERTIES C_STANDARD 99)
add_executable(consumer_cpp consumer.cpp)
target_link_libraries(consumer_cpp PRIVATE cpc::cpc)
