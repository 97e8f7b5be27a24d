# A tiny program built against an installed compasscal (tests/install_consumer.sh).
cmake_minimum_required(VERSION 3.16)
project(compasscal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(compasscal REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE compasscal::compasscal)
