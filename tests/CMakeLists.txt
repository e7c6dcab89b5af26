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
  add_executable(pneuma_tool_tests main.cpp test_tool.cpp)
  target_link_libraries(pneuma_tool_tests PRIVATE pneuma::baker doctest::doctest)
  target_compile_definitions(pneuma_tool_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>")
  add_dependencies(pneuma_tool_tests pneuma-bake)
  doctest_discover_tests(pneuma_tool_tests TEST_PREFIX "tool: ")

  # Learning (issue 4) over a test-only synthetic corpus fixture (corpus_fixture.*), and the
  # fixture as a command for scripts/learn-scale.sh (paper-scale timing).
  find_package(Eigen3 3.4 CONFIG REQUIRED)
  find_package(nlohmann_json 3.11 CONFIG REQUIRED)
  add_library(pneuma_corpus_fixture STATIC corpus_fixture.cpp)
  target_link_libraries(pneuma_corpus_fixture PUBLIC pneuma::baker Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
  add_executable(pneuma_learn_tests main.cpp test_learn.cpp test_learn_tool.cpp)
  target_link_libraries(pneuma_learn_tests PRIVATE pneuma_corpus_fixture doctest::doctest)
  target_compile_definitions(pneuma_learn_tests PRIVATE PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>"
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_dependencies(pneuma_learn_tests pneuma-bake)
  doctest_discover_tests(pneuma_learn_tests TEST_PREFIX "learn: ")
  add_executable(pneuma_make_corpus make_corpus.cpp)
  target_link_libraries(pneuma_make_corpus PRIVATE pneuma_corpus_fixture)
endif()

# Every public header compiles on its own (C headers as C and as C++).
file(GLOB _c_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.h)
file(GLOB _cxx_headers RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/pneuma/*.hpp
  ${PROJECT_SOURCE_DIR}/include/pneuma/baker/*.hpp)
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
set_target_properties(pneuma_header_check PROPERTIES C_STANDARD 99)
target_compile_options(pneuma_header_check PRIVATE -Wall -Wextra -Werror)
