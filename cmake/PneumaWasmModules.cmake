# The WebAssembly build, configured with emcmake (by the native build's PNEUMA_BUILD_WASM,
# cmake/PneumaWasm.cmake, or by hand, README "WebAssembly"): pneuma::runtime as
# pneuma_runtime.wasm + its ES module wrapper (runtime/wasm), and the clip tools module built from
# pneuma::baker_core's own sources (baker/wasm: the CSV importer, curve fit and .pnc writer the
# studio page uses). Nothing else of the project is built here.
option(PNEUMA_WASM_SIMD128 "Build the WebAssembly SIMD128 kernel set into the modules" ON)
set(PNEUMA_BUILD_BAKER OFF)  # baker/ then builds only pneuma::baker_core
set(PNEUMA_BUILD_TESTS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE OFF)  # one static module: no relocatable code

# nlohmann-json (header-only) for baker_core: the native build passes the folder holding
# nlohmann/json.hpp. Only that subfolder is put on the include path (a link to it), never the
# host's whole /usr/include, whose C library headers would shadow emscripten's.
set(PNEUMA_WASM_JSON_INCLUDE_DIR "/usr/include" CACHE PATH "Folder holding nlohmann/json.hpp")
if(NOT EXISTS ${PNEUMA_WASM_JSON_INCLUDE_DIR}/nlohmann/json.hpp)
  message(FATAL_ERROR "PNEUMA_WASM_JSON_INCLUDE_DIR: no nlohmann/json.hpp in '${PNEUMA_WASM_JSON_INCLUDE_DIR}' (apt-get install nlohmann-json3-dev)")
endif()
set(_json_dir ${CMAKE_BINARY_DIR}/nlohmann_json)
file(MAKE_DIRECTORY ${_json_dir}/include)
file(CREATE_LINK ${PNEUMA_WASM_JSON_INCLUDE_DIR}/nlohmann ${_json_dir}/include/nlohmann SYMBOLIC)
# A package config for baker/CMakeLists.txt's find_package(nlohmann_json 3.11 CONFIG).
file(WRITE ${_json_dir}/nlohmann_jsonConfig.cmake
  "if(NOT TARGET nlohmann_json::nlohmann_json)\n"
  "  add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED GLOBAL)\n"
  "  set_target_properties(nlohmann_json::nlohmann_json PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${_json_dir}/include)\n"
  "endif()\n")
file(STRINGS ${PNEUMA_WASM_JSON_INCLUDE_DIR}/nlohmann/detail/abi_macros.hpp _json_version
  REGEX "#define NLOHMANN_JSON_VERSION_(MAJOR|MINOR) ")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*MINOR ([0-9]+).*" "\\1.\\2" _json_version "${_json_version}")
file(WRITE ${_json_dir}/nlohmann_jsonConfigVersion.cmake
  "set(PACKAGE_VERSION ${_json_version})\n"
  "set(PACKAGE_VERSION_COMPATIBLE TRUE)\n"
  "if(PACKAGE_FIND_VERSION VERSION_GREATER PACKAGE_VERSION)\n  set(PACKAGE_VERSION_COMPATIBLE FALSE)\nendif()\n")
set(nlohmann_json_DIR ${_json_dir} CACHE PATH "" FORCE)

add_subdirectory(runtime)
add_subdirectory(runtime/wasm)
add_subdirectory(baker)
add_subdirectory(baker/wasm)
