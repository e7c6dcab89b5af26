find_package(doctest CONFIG REQUIRED)
include(doctest)

# Runtime and asset tests: the runtime plus the header-only-dependency asset writer
# (pneuma::baker_core), so this binary also cross-builds for AArch64 and runs under qemu.
add_executable(pneuma_tests
  main.cpp test_container.cpp test_baked.cpp test_simd.cpp test_alloc.cpp test_malformed.cpp test_golden.cpp)
target_link_libraries(pneuma_tests PRIVATE pneuma::runtime pneuma::baker_core doctest::doctest)
target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
if(PNEUMA_NO_SIMD)
  target_compile_definitions(pneuma_tests PRIVATE PNEUMA_TEST_NO_SIMD)
endif()
doctest_discover_tests(pneuma_tests TEST_PREFIX "runtime: ")

# Tool and baker tests.
if(PNEUMA_BUILD_BAKER)
  add_executable(pneuma_tool_tests main.cpp test_tool.cpp test_bake.cpp)
  target_link_libraries(pneuma_tool_tests PRIVATE pneuma::baker doctest::doctest)
  target_compile_definitions(pneuma_tool_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>")
  add_dependencies(pneuma_tool_tests pneuma-bake)
  doctest_discover_tests(pneuma_tool_tests TEST_PREFIX "tool: ")
endif()

# Every public header compiles on its own (C headers as C and as C++).
file(GLOB _c_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.h)
file(GLOB _cxx_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.hpp
  ${PROJECT_SOURCE_DIR}/include/pneuma/baker/*.hpp)
if(NOT PNEUMA_BUILD_VULKAN)  # pneuma/vulkan.h needs the Vulkan headers
  list(REMOVE_ITEM _c_headers pneuma/vulkan.h)
endif()
set(_hdr_sources)
foreach(h IN LISTS _c_headers _cxx_headers)
  string(MAKE_C_IDENTIFIER ${h} id)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.cpp "#include \"${h}\"\n#include \"${h}\"\n")
  list(APPEND _hdr_sources ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.cpp)
endforeach()
foreach(h IN LISTS _c_headers)
  string(MAKE_C_IDENTIFIER ${h} id)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.c "#include \"${h}\"\n")
  list(APPEND _hdr_sources ${CMAKE_CURRENT_BINARY_DIR}/hdr/${id}.c)
endforeach()
add_library(pneuma_header_check OBJECT ${_hdr_sources})
target_link_libraries(pneuma_header_check PRIVATE pneuma::baker_core)
if(PNEUMA_BUILD_BAKER)
  target_link_libraries(pneuma_header_check PRIVATE pneuma::baker)
endif()
if(PNEUMA_BUILD_VULKAN)
  target_link_libraries(pneuma_header_check PRIVATE Vulkan::Headers)
endif()
set_target_properties(pneuma_header_check PROPERTIES C_STANDARD 99)
target_compile_options(pneuma_header_check PRIVATE -Wall -Wextra -Werror)

# The Vulkan evaluator's tests: their own executable (links pneuma::vulkan).
if(PNEUMA_BUILD_VULKAN)
  add_subdirectory(vulkan)
endif()

# glTF output through the Khronos glTF Validator (installed with npm by the script; skipped
# when node/npm are missing or offline).
if(PNEUMA_BUILD_BAKER)
  add_test(NAME "tool: glTF output passes the Khronos glTF Validator"
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/validate-gltf.sh $<TARGET_FILE:pneuma_tool_tests> ${CMAKE_BINARY_DIR}/npm)
  set_tests_properties("tool: glTF output passes the Khronos glTF Validator" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
