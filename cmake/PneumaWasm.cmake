# PNEUMA_BUILD_WASM (AUTO, ON or OFF): the WebAssembly build of the runtime and the clip tools
# (cmake/PneumaWasmModules.cmake), configured with emscripten's emcmake as a sub-build of this
# one (build/wasm), writing the modules into build/share/pneuma/studio with the breath studio's
# page (baker/studio), where `pneuma-bake studio` finds them. AUTO builds it when emcmake and node
# are found. Tests: tests/CMakeLists.txt ("wasm: ...", "studio: ...").
set(PNEUMA_BUILD_WASM AUTO CACHE STRING "Build the WebAssembly runtime and the studio page: AUTO (when emscripten and node are found), ON, OFF")
set_property(CACHE PNEUMA_BUILD_WASM PROPERTY STRINGS AUTO ON OFF)
option(PNEUMA_WASM_SIMD128 "Put the WebAssembly SIMD128 kernel set into the wasm modules (engines without SIMD128 then refuse them)" ON)
set(PNEUMA_WASM_ENABLED OFF)
set(PNEUMA_WASM_MISSING "")
if(NOT PNEUMA_BUILD_WASM STREQUAL "OFF" AND NOT CMAKE_CROSSCOMPILING)
  find_program(PNEUMA_EMCMAKE emcmake)
  find_program(PNEUMA_NODE node)
  # emcc's JS optimizer needs acorn on node's module path (Debian: /usr/share/nodejs).
  find_path(PNEUMA_ACORN_PATH acorn/package.json PATHS /usr/share/nodejs /usr/lib/node_modules /usr/local/lib/node_modules)
  if(NOT PNEUMA_EMCMAKE)
    set(PNEUMA_WASM_MISSING "emscripten (emcmake) not found: apt-get install emscripten")
  elseif(NOT PNEUMA_NODE)
    set(PNEUMA_WASM_MISSING "node not found: apt-get install nodejs")
  elseif(NOT PNEUMA_ACORN_PATH)
    set(PNEUMA_WASM_MISSING "the node module acorn (emcc needs it) not found: apt-get install node-acorn")
  else()
    set(PNEUMA_WASM_ENABLED ON)
  endif()
  if(PNEUMA_BUILD_WASM STREQUAL "ON" AND NOT PNEUMA_WASM_ENABLED)
    message(FATAL_ERROR "PNEUMA_BUILD_WASM=ON: ${PNEUMA_WASM_MISSING}")
  endif()
  if(PNEUMA_WASM_MISSING)
    message(STATUS "WebAssembly build off: ${PNEUMA_WASM_MISSING}")
  endif()
endif()

if(PNEUMA_WASM_ENABLED)
  include(ExternalProject)
  find_path(PNEUMA_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
  set(PNEUMA_STUDIO_DIR ${CMAKE_BINARY_DIR}/share/pneuma/studio)
  set(_env ${CMAKE_COMMAND} -E env "NODE_PATH=${PNEUMA_ACORN_PATH}")
  set(_launchers)
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    list(APPEND _launchers -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_C_COMPILER_LAUNCHER} -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()
  ExternalProject_Add(pneuma_wasm
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${CMAKE_BINARY_DIR}/wasm
    CONFIGURE_COMMAND ${_env} ${PNEUMA_EMCMAKE} ${CMAKE_COMMAND} -S <SOURCE_DIR> -B <BINARY_DIR> -G ${CMAKE_GENERATOR}
      -DCMAKE_BUILD_TYPE=Release -DPNEUMA_WASM_OUTPUT_DIR=${PNEUMA_STUDIO_DIR} -DPNEUMA_NO_SIMD=${PNEUMA_NO_SIMD} -DPNEUMA_WASM_SIMD128=${PNEUMA_WASM_SIMD128}
      -DPNEUMA_WASM_JSON_INCLUDE_DIR=${PNEUMA_JSON_INCLUDE_DIR} ${_launchers}
    BUILD_COMMAND ${_env} ${CMAKE_COMMAND} --build <BINARY_DIR>
    BUILD_BYPRODUCTS ${PNEUMA_STUDIO_DIR}/pneuma_runtime.wasm ${PNEUMA_STUDIO_DIR}/clip_tools.wasm
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON  # the sub-build's own ninja decides what changed
    USES_TERMINAL_BUILD ON)
  # The studio page (plain files) beside the modules.
  set(_page index.html studio.css studio.js timeline.js trajectory.js character_view.js)
  set(_page_out)
  foreach(f IN LISTS _page)
    add_custom_command(OUTPUT ${PNEUMA_STUDIO_DIR}/${f} DEPENDS ${PROJECT_SOURCE_DIR}/baker/studio/${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/baker/studio/${f} ${PNEUMA_STUDIO_DIR}/${f})
    list(APPEND _page_out ${PNEUMA_STUDIO_DIR}/${f})
  endforeach()
  add_custom_target(pneuma_studio_page ALL DEPENDS ${_page_out} pneuma_wasm)
  install(DIRECTORY ${PNEUMA_STUDIO_DIR} DESTINATION ${CMAKE_INSTALL_DATADIR}/pneuma)
endif()
