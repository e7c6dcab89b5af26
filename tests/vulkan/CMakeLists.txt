# pneuma_vulkan_tests: the GPU evaluator against the CPU scalar reference, on whatever Vulkan
# implementation exists; CTest pins Mesa's lavapipe (software Vulkan) when it is installed, so
# the suite runs on any CI machine. A separate executable so pneuma_tests never needs Vulkan.
add_executable(pneuma_vulkan_tests ../main.cpp test_vulkan_eval.cpp test_vulkan_api.cpp)
# pneuma_vulkan_volk: the tests call a few raw Vulkan functions (the library's loaded pointers).
target_link_libraries(pneuma_vulkan_tests PRIVATE pneuma::vulkan pneuma_vulkan_volk pneuma::baker_core doctest::doctest)
target_compile_definitions(pneuma_vulkan_tests PRIVATE PNEUMA_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../data")
target_compile_options(pneuma_vulkan_tests PRIVATE -Wall -Wextra -Wno-missing-field-initializers)

set(PNEUMA_LAVAPIPE_ICD /usr/share/vulkan/icd.d/lvp_icd.x86_64.json CACHE FILEPATH
    "Vulkan ICD manifest the Vulkan tests pin (Mesa lavapipe); empty = the system's drivers")
set(_vk_env)
if(PNEUMA_LAVAPIPE_ICD AND EXISTS ${PNEUMA_LAVAPIPE_ICD})
  # An implementation exists, so failing to create a device is a failure, not a skip.
  set(_vk_env "VK_ICD_FILENAMES=${PNEUMA_LAVAPIPE_ICD}" "VK_DRIVER_FILES=${PNEUMA_LAVAPIPE_ICD}" "PNEUMA_VK_REQUIRE=1")
else()
  message(STATUS "pneuma: lavapipe ICD not found (${PNEUMA_LAVAPIPE_ICD}): Vulkan tests use the system drivers and skip without one")
endif()
doctest_discover_tests(pneuma_vulkan_tests
  PROPERTIES ENVIRONMENT "${_vk_env}" SKIP_REGULAR_EXPRESSION "PNEUMA_VK_SKIP")

# The whole suite once more under the Khronos validation layer (with synchronization
# validation): every warning or error the layer reports fails the test that caused it.
find_file(PNEUMA_VALIDATION_LAYER_JSON VkLayer_khronos_validation.json
  PATHS /usr/share/vulkan/explicit_layer.d /usr/local/share/vulkan/explicit_layer.d /etc/vulkan/explicit_layer.d NO_DEFAULT_PATH)
if(PNEUMA_VALIDATION_LAYER_JSON)
  set(_val_env ${_vk_env} VK_INSTANCE_LAYERS=VK_LAYER_KHRONOS_validation PNEUMA_VK_VALIDATION=1)
  if(PNEUMA_SANITIZE MATCHES "address")
    # The validation layer (1.3.239) leaks about 40 KB of its own allocations per run and is
    # unloaded at vkDestroyInstance, so LSan cannot suppress it by name. Leak checking stays on
    # for pneuma_vulkan_tests' own entries, which run the same code without the layer.
    list(APPEND _val_env ASAN_OPTIONS=detect_leaks=0)
  endif()
  add_test(NAME pneuma_vulkan_validation COMMAND pneuma_vulkan_tests)
  set_tests_properties(pneuma_vulkan_validation PROPERTIES
    ENVIRONMENT "${_val_env}" SKIP_REGULAR_EXPRESSION "PNEUMA_VK_SKIP")
else()
  message(STATUS "pneuma: Khronos validation layer not installed: no pneuma_vulkan_validation test")
endif()

# Linking: an engine that links libvulkan and calls its prototypes still works with
# pneuma::vulkan linked in; and pneuma::vulkan alone adds no libvulkan dependency.
find_package(Vulkan REQUIRED)
add_executable(pneuma_vulkan_engine_link_check engine_link_check.cpp header_alone.c)
target_link_libraries(pneuma_vulkan_engine_link_check PRIVATE pneuma::vulkan Vulkan::Vulkan)
add_test(NAME pneuma_vulkan_engine_link COMMAND pneuma_vulkan_engine_link_check)
set_tests_properties(pneuma_vulkan_engine_link PROPERTIES ENVIRONMENT "${_vk_env}" SKIP_RETURN_CODE 77)
find_program(PNEUMA_READELF NAMES readelf)
if(PNEUMA_READELF)
  add_test(NAME pneuma_vulkan_no_link_dependency
    COMMAND ${CMAKE_COMMAND} -DREADELF=${PNEUMA_READELF} -DEXE=$<TARGET_FILE:pneuma_vulkan_tests>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_no_libvulkan.cmake)
endif()
