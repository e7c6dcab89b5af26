# The clip tools module for the studio page (clip_tools.wasm + clip_tools.js + clip_tools.mjs):
# pneuma::baker_core, i.e. the very sources `pneuma-bake clip` links (baker/CMakeLists.txt), built
# with emscripten under emcmake (cmake/PneumaWasmModules.cmake). Link flags as the runtime module.
add_executable(pneuma_clip_tools_wasm clip_tools.cpp)
target_link_libraries(pneuma_clip_tools_wasm PRIVATE pneuma::baker_core nlohmann_json::nlohmann_json)
set_target_properties(pneuma_clip_tools_wasm PROPERTIES OUTPUT_NAME clip_tools SUFFIX .js
  RUNTIME_OUTPUT_DIRECTORY ${PNEUMA_WASM_OUTPUT_DIR})
target_link_options(pneuma_clip_tools_wasm PRIVATE ${PNEUMA_WASM_LINK_FLAGS} -sEXPORT_NAME=createClipTools
  "-sEXPORTED_FUNCTIONS=[_pnt_import_csv,_pnt_clip_from_samples,_pnt_message,_pnt_report,_pnt_bytes,_pnt_size,_pnt_free,_pnt_alloc,_pnt_dealloc]")
add_custom_command(OUTPUT ${PNEUMA_WASM_OUTPUT_DIR}/clip_tools.mjs DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/clip_tools.mjs
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/clip_tools.mjs ${PNEUMA_WASM_OUTPUT_DIR}/clip_tools.mjs)
add_custom_target(pneuma_clip_tools_wrapper ALL DEPENDS ${PNEUMA_WASM_OUTPUT_DIR}/clip_tools.mjs)
