# A game project outside the source tree: finds the installed package and links the runtime.
cmake_minimum_required(VERSION 3.25)
project(pneuma_consumer LANGUAGES C CXX)
find_package(pneuma 0.1 CONFIG REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE pneuma::runtime)
set_target_properties(consumer PROPERTIES C_STANDARD 11 LINKER_LANGUAGE CXX)

# Where the package was built with the Vulkan evaluator: it links from the installed package
# too (its config finds the Vulkan headers; no libvulkan needed at link time).
if(TARGET pneuma::vulkan)
  add_executable(consumer_vulkan vulkan.c)
  target_link_libraries(consumer_vulkan PRIVATE pneuma::vulkan)
  set_target_properties(consumer_vulkan PROPERTIES C_STANDARD 11 LINKER_LANGUAGE CXX)
endif()
