# A game project outside the source tree: finds the installed package and links the runtime.
cmake_minimum_required(VERSION 3.25)
project(pneuma_consumer LANGUAGES C CXX)
find_package(pneuma 0.1 CONFIG REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE pneuma::runtime)
set_target_properties(consumer PROPERTIES C_STANDARD 11 LINKER_LANGUAGE CXX)
