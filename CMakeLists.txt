cmake_minimum_required(VERSION 3.25)
project(pneuma VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PNEUMA_BUILD_BAKER "Build the offline baker library and pneuma-bake" ON)
option(PNEUMA_BUILD_SAMPLES "Build the samples" ON)
option(PNEUMA_BUILD_TESTS "Build the tests" ON)
option(PNEUMA_BUILD_BENCH "Build the benchmarks" ON)
option(PNEUMA_NO_SIMD "Build only the scalar reference kernels" OFF)
set(PNEUMA_SANITIZE "" CACHE STRING "Sanitizers to build with: empty, address,undefined or thread")
option(PNEUMA_BUILD_FUZZ "Build the libFuzzer harnesses (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)

if(EMSCRIPTEN)  # the WebAssembly build (emcmake): the runtime and the clip tools as .wasm modules, nothing else
  include(PneumaWasmModules)
  return()
endif()
include(PneumaVulkan)  # option PNEUMA_BUILD_VULKAN (default ON when Vulkan headers, glslc and volk are found)
include(PneumaWasm)    # PNEUMA_BUILD_WASM (default AUTO: when emscripten and node are found): runtime + studio page in WebAssembly

if(PNEUMA_SANITIZE)
  add_compile_options(-fsanitize=${PNEUMA_SANITIZE} -fno-omit-frame-pointer)
  if(NOT PNEUMA_SANITIZE STREQUAL "thread")
    add_compile_options(-fno-sanitize-recover=all)
  endif()
  add_link_options(-fsanitize=${PNEUMA_SANITIZE})
endif()

if(PNEUMA_BUILD_FUZZ)  # every library the harnesses link gets libFuzzer coverage and ASan + UBSan
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PNEUMA_BUILD_FUZZ needs clang (libFuzzer)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(runtime)
if(PNEUMA_BUILD_VULKAN)
  add_subdirectory(runtime/vulkan)
endif()
if(PNEUMA_BUILD_BAKER OR PNEUMA_BUILD_TESTS OR PNEUMA_BUILD_BENCH OR PNEUMA_BUILD_FUZZ)  # baker_core: test, benchmark and fuzz assets
  add_subdirectory(baker)
endif()
if(PNEUMA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PNEUMA_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PNEUMA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PNEUMA_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()

# ---- install + package config ----
include(CMakePackageConfigHelpers)
install(DIRECTORY include/pneuma DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN "baker" EXCLUDE)
install(EXPORT pneumaTargets NAMESPACE pneuma:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneuma)
configure_package_config_file(cmake/pneumaConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/pneumaConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneuma)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pneumaConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pneumaConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pneumaConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneuma)
