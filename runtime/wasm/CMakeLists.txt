# pneuma::runtime in WebAssembly (emscripten): pneuma_runtime.wasm, its emscripten loader
# pneuma_runtime.js (-sMODULARIZE -sEXPORT_ES6) and the hand-written ES module pneuma.mjs over
# the raw exports (the API a page or node uses). Configured only under emcmake: the native
# build's PNEUMA_BUILD_WASM runs that configure (cmake/PneumaWasm.cmake), or by hand:
#   emcmake cmake -S . -B build-wasm -G Ninja && cmake --build build-wasm
# Outputs go to ${PNEUMA_WASM_OUTPUT_DIR} (default build-wasm/web).
set(PNEUMA_WASM_OUTPUT_DIR ${CMAKE_BINARY_DIR}/web CACHE PATH "Where the .wasm, .js and .mjs files go")

# Every function of pneuma.h and clip.h, plus the wrapper's helpers (wasm_support.c).
set(_exports
  pn_result_message pn_container_open pn_container_section pn_crc32 pn_hash_name
  pn_baked_load pn_baked_vertex_count pn_baked_affected_count pn_baked_basis_count pn_baked_joint_count
  pn_baked_ranges pn_baked_lod_error_mm pn_baked_lod_for_error pn_baked_affected_indices pn_baked_metadata
  pn_baked_joint_name pn_baked_find_joint
  pn_weights pn_eval_job_validate pn_evaluate pn_evaluate_sparse pn_evaluate_batch pn_evaluate_batch_dense
  pn_collapse pn_evaluate_collapsed pn_pose
  pn_active_isa pn_isa_supported pn_set_isa pn_isa_name
  pn_clip_load pn_clip_duration pn_clip_event_count pn_clip_events pn_clip_metadata pn_clip_cursor_reset
  pn_clip_wrap_time pn_clip_sample
  pn_breath_params_preset pn_breath_params_validate pn_breath_rest_mean pn_breath_gen_init pn_breath_gen_step
  pn_breath_npc_init pn_breath_npc_play_clip pn_breath_npc_play_procedural pn_breath_npc_seek pn_breath_npc_update
  pnw_alloc pnw_free pnw_sizeof pnw_baked_info pnw_clip_info pnw_npc_controls)
list(TRANSFORM _exports PREPEND "_")
string(JOIN "," _exports_csv ${_exports})

# Link flags shared with the clip tools module (baker/wasm): an ES module factory, no file
# system, no entry point, memory that may grow at load time (never per frame).
set(PNEUMA_WASM_LINK_FLAGS
  -O3 --no-entry -sMODULARIZE=1 -sEXPORT_ES6=1 -sENVIRONMENT=web -sFILESYSTEM=0
  -sALLOW_MEMORY_GROWTH=1 -sTOTAL_STACK=262144 -sMALLOC=emmalloc
  "-sEXPORTED_RUNTIME_METHODS=[HEAPU8,HEAP32,HEAPU32,HEAPF32]" CACHE INTERNAL "")

add_executable(pneuma_runtime_wasm wasm_support.c)
target_link_libraries(pneuma_runtime_wasm PRIVATE pneuma::runtime)
set_target_properties(pneuma_runtime_wasm PROPERTIES OUTPUT_NAME pneuma_runtime SUFFIX .js
  RUNTIME_OUTPUT_DIRECTORY ${PNEUMA_WASM_OUTPUT_DIR})
target_link_options(pneuma_runtime_wasm PRIVATE ${PNEUMA_WASM_LINK_FLAGS}
  -sEXPORT_NAME=createPneumaRuntime "-sEXPORTED_FUNCTIONS=[${_exports_csv}]")
# The wrapper is plain source, copied beside the module.
add_custom_command(OUTPUT ${PNEUMA_WASM_OUTPUT_DIR}/pneuma.mjs DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pneuma.mjs
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/pneuma.mjs ${PNEUMA_WASM_OUTPUT_DIR}/pneuma.mjs)
add_custom_target(pneuma_runtime_wrapper ALL DEPENDS ${PNEUMA_WASM_OUTPUT_DIR}/pneuma.mjs)
