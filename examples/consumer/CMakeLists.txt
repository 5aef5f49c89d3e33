cmake_minimum_required(VERSION 3.25)
project(silo LANGUAGES CXX)
find_package(grandis 0.2 CONFIG REQUIRED COMPONENTS dynamics)
add_executable(silo main.cpp)
target_link_libraries(silo PRIVATE grandis::dynamics)   # or grandis::grandis, grandis::dem
