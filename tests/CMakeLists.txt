find_package(doctest CONFIG REQUIRED)
include(doctest)

# Runtime tests: only the runtime (plus the baker's writer to make assets).
add_executable(pneuma_tests
  main.cpp test_container.cpp)
target_link_libraries(pneuma_tests PRIVATE pneuma::runtime doctest::doctest)
if(PNEUMA_BUILD_BAKER)
  target_sources(pneuma_tests PRIVATE test_baked.cpp test_simd.cpp test_alloc.cpp test_malformed.cpp test_golden.cpp test_tool.cpp)
  target_link_libraries(pneuma_tests PRIVATE pneuma::baker)
  target_compile_definitions(pneuma_tests PRIVATE
    PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PNEUMA_BAKE_EXE="$<TARGET_FILE:pneuma-bake>")
  add_dependencies(pneuma_tests pneuma-bake)
endif()
doctest_discover_tests(pneuma_tests)
