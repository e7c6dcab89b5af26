# pneuma::baker_core: asset writers and readers that need only nlohmann-json (header-only),
# so the runtime tests can be cross-built for AArch64 with nothing but the standard library.
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
add_library(pneuma_baker_core STATIC
  io.cpp container_writer.cpp baked_writer.cpp info.cpp synthetic_asset.cpp)
add_library(pneuma::baker_core ALIAS pneuma_baker_core)
target_link_libraries(pneuma_baker_core PUBLIC pneuma::runtime PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(pneuma_baker_core PRIVATE -Wall -Wextra)

if(NOT PNEUMA_BUILD_BAKER)
  return()
endif()

# pneuma::baker: the offline library (Eigen, GLM, tinygltf, Draco live here) and the
# pneuma-bake tool, a thin command layer over it.
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)

find_package(draco CONFIG REQUIRED)

add_library(pneuma_baker STATIC baker.cpp
  tinygltf_impl.cpp gltf_import.cpp obj_import.cpp character_import.cpp joint_map.cpp
  gltf_export.cpp morph_targets.cpp preview.cpp
  bake.cpp bake_geometry.cpp synthetic_model.cpp heatmap.cpp)
add_library(pneuma::baker ALIAS pneuma_baker)
target_link_libraries(pneuma_baker PUBLIC pneuma::baker_core PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen glm::glm)
# tinygltf is compiled here (tinygltf_impl.cpp) with Draco decoding; Draco is the shared library
# (the static one carries its own tinygltf, see TOOLCHAIN.md). Public: tests build glTF files
# with the same tinygltf configuration (baker/tinygltf_include.hpp).
target_link_libraries(pneuma_baker PUBLIC draco::draco)
target_compile_options(pneuma_baker PRIVATE -Wall -Wextra)

add_executable(pneuma-bake tool/main.cpp tool/cmd_info.cpp tool/cmd_preview.cpp tool/cmd_bake.cpp)
target_link_libraries(pneuma-bake PRIVATE pneuma::baker)
install(TARGETS pneuma-bake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
