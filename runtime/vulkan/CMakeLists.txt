# pneuma::vulkan: the GPU evaluator (compute shaders over the baked bases). Depends on
# pneuma::runtime only. Vulkan is loaded at run time through volk, so this library needs the
# Vulkan headers but never links libvulkan; shaders are compiled with glslc at build time,
# validated with spirv-val and embedded as C arrays.
set(_shader ${CMAKE_CURRENT_SOURCE_DIR}/shaders/blend.comp)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${_gen})
set(_incs)
foreach(_variant f32 i16)
  if(_variant STREQUAL "i16")
    set(_def -DPN_INT16=1)
  else()
    set(_def -DPN_INT16=0)
  endif()
  set(_spv ${_gen}/blend_${_variant}.spv)
  set(_inc ${_gen}/blend_${_variant}.spv.inc)
  add_custom_command(
    OUTPUT ${_inc}
    COMMAND ${PNEUMA_GLSLC} --target-env=vulkan1.1 -O ${_def} -o ${_spv} ${_shader}
    COMMAND ${PNEUMA_SPIRV_VAL} --target-env vulkan1.1 ${_spv}
    COMMAND ${PNEUMA_GLSLC} --target-env=vulkan1.1 -O ${_def} -mfmt=c -o ${_inc} ${_shader}
    DEPENDS ${_shader}
    COMMENT "glslc + spirv-val: blend.comp (${_variant})"
    VERBATIM)
  list(APPEND _incs ${_inc})
endforeach()
add_custom_target(pneuma_vulkan_shaders DEPENDS ${_incs})

add_library(pneuma_vulkan STATIC context.cpp model.cpp batch.cpp standalone.cpp volk_impl.c ${_incs})
add_library(pneuma::vulkan ALIAS pneuma_vulkan)
add_dependencies(pneuma_vulkan pneuma_vulkan_shaders)
set_target_properties(pneuma_vulkan PROPERTIES OUTPUT_NAME pneuma_vulkan EXPORT_NAME vulkan)
target_include_directories(pneuma_vulkan PRIVATE ${_gen} ${PNEUMA_VOLK_INCLUDE_DIR})
target_link_libraries(pneuma_vulkan PUBLIC pneuma::runtime Vulkan::Headers PRIVATE ${CMAKE_DL_LIBS})
# Vulkan structs are initialized as `VkFooInfo info{VK_STRUCTURE_TYPE_FOO_INFO};`, which zeroes
# every other member on purpose: -Wmissing-field-initializers would flag each one.
target_compile_options(pneuma_vulkan PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -Wall -Wextra -Wno-missing-field-initializers>)
install(TARGETS pneuma_vulkan EXPORT pneumaTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
