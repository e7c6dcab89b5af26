add_executable(vulkan_crowd main.cpp)
target_link_libraries(vulkan_crowd PRIVATE pneuma::vulkan)
if(PNEUMA_BUILD_TESTS)
  # Runs on Mesa's lavapipe where installed (software Vulkan); exit 77 = no Vulkan at all, a skip
  # (through scripts/skip.sh: a failure under CI=true).
  set(_icd /usr/share/vulkan/icd.d/lvp_icd.x86_64.json)
  add_test(NAME sample_vulkan_crowd COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/skip.sh $<TARGET_FILE:vulkan_crowd>
           ${PROJECT_SOURCE_DIR}/tests/data/golden_v1.pnb 256 30)
  set_tests_properties(sample_vulkan_crowd PROPERTIES SKIP_RETURN_CODE 77)
  if(EXISTS ${_icd})
    set_tests_properties(sample_vulkan_crowd PROPERTIES ENVIRONMENT "VK_ICD_FILENAMES=${_icd};VK_DRIVER_FILES=${_icd}")
  endif()
endif()
