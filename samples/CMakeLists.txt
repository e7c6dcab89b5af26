# Samples: one folder each, written for a game programmer to copy from. Built in CI and run as tests.
if(PNEUMA_BUILD_BAKER)
  add_executable(pneuma_quickstart quickstart/main.cpp)
  target_link_libraries(pneuma_quickstart PRIVATE pneuma::runtime pneuma::baker_core)
  add_executable(pneuma_sample_engine_integration engine_integration/main.cpp)
  target_link_libraries(pneuma_sample_engine_integration PRIVATE pneuma::runtime pneuma::baker_core)
  add_executable(pneuma_sample_crowd crowd/main.cpp)
  target_link_libraries(pneuma_sample_crowd PRIVATE pneuma::runtime pneuma::baker_core)
endif()

add_executable(pneuma_sample_c_api c_api/main.c)
target_link_libraries(pneuma_sample_c_api PRIVATE pneuma::runtime)
set_target_properties(pneuma_sample_c_api PROPERTIES C_STANDARD 11 LINKER_LANGUAGE CXX)

add_executable(pneuma_sample_breath_crowd breath_crowd/main.c)
target_link_libraries(pneuma_sample_breath_crowd PRIVATE pneuma::runtime)
set_target_properties(pneuma_sample_breath_crowd PROPERTIES C_STANDARD 11 LINKER_LANGUAGE CXX)

if(PNEUMA_BUILD_TESTS)
  if(PNEUMA_BUILD_BAKER)
    add_test(NAME "sample: quickstart" COMMAND pneuma_quickstart ${CMAKE_CURRENT_BINARY_DIR}/quickstart_out)
    add_test(NAME "sample: engine_integration" COMMAND pneuma_sample_engine_integration)
    add_test(NAME "sample: engine_integration (file + clip)" COMMAND pneuma_sample_engine_integration
      ${PROJECT_SOURCE_DIR}/tests/data/golden_v1.pnb ${PROJECT_SOURCE_DIR}/tests/data/golden_clip_v1.pnc)
    add_test(NAME "sample: crowd" COMMAND pneuma_sample_crowd)
  endif()
  add_test(NAME "sample: c_api" COMMAND pneuma_sample_c_api ${PROJECT_SOURCE_DIR}/tests/data/golden_v1.pnb)
  add_test(NAME "sample: breath_crowd" COMMAND pneuma_sample_breath_crowd ${PROJECT_SOURCE_DIR}/tests/data/golden_v1.pnb
    ${PROJECT_SOURCE_DIR}/tests/data/golden_clip_v1.pnc)
endif()

if(PNEUMA_BUILD_VULKAN)
  add_subdirectory(vulkan_crowd)
endif()
