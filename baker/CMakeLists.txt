# pneuma::baker_core: asset writers and readers that need only nlohmann-json (header-only),
# so the runtime tests can be cross-built for AArch64 with nothing but the standard library.
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
add_library(pneuma_baker_core STATIC
  io.cpp container_writer.cpp baked_writer.cpp info.cpp synthetic_asset.cpp
  clip_table.cpp clip_import.cpp clip_fit.cpp clip_writer.cpp clip_anim.cpp
  template_mesh.cpp model_file.cpp)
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
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(Threads REQUIRED)

find_package(draco CONFIG REQUIRED)

add_library(pneuma_baker STATIC baker.cpp clip_gltf.cpp
  mesh.cpp remesh.cpp implicit_body.cpp body_template.cpp render.cpp shape_space.cpp breathing.cpp
  synth_corpus.cpp mesh_import.cpp gltf_mesh_read.cpp pictures.cpp
  shape_fitter.cpp breathscape.cpp learn.cpp training_report.cpp svg.cpp mesh_io.cpp corpus_dir.cpp
  tinygltf_impl.cpp gltf_import.cpp obj_import.cpp character_import.cpp character_orientation.cpp joint_map.cpp joint_structure.cpp
  gltf_export.cpp morph_targets.cpp preview.cpp
  bake/bake.cpp bake/model_view.cpp bake/classes.cpp bake/align.cpp bake/fit.cpp bake/bases.cpp bake/transfer.cpp
  bake/surface.cpp bake/calibrate.cpp bake/normals.cpp bake/compress.cpp bake/pose_map.cpp bake/write.cpp bake/fidelity.cpp bake/report.cpp
  bake/files.cpp bake/closest_point.cpp poisson.cpp synthetic_model.cpp learned_view.cpp bake_clip.cpp demo.cpp)
add_library(pneuma::baker ALIAS pneuma_baker)
# tinygltf is compiled here (tinygltf_impl.cpp) with Draco decoding, not Debian's libtinygltf
# (built without Draco); Draco is the shared library (the static one carries its own tinygltf,
# see TOOLCHAIN.md). Every user of tinygltf types includes baker/tinygltf_include.hpp.
target_link_libraries(pneuma_baker PUBLIC pneuma::baker_core Threads::Threads draco::draco
  PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen glm::glm PkgConfig::STB)
target_compile_options(pneuma_baker PRIVATE -Wall -Wextra)

add_executable(pneuma-bake tool/main.cpp tool/cmd_info.cpp tool/cmd_clip.cpp tool/cmd_breath.cpp
  tool/cmd_synth.cpp tool/cmd_render.cpp tool/cmd_learn.cpp tool/cmd_reconstruct.cpp
  tool/cmd_preview.cpp tool/cmd_bake.cpp tool/cmd_demo.cpp)
target_link_libraries(pneuma-bake PRIVATE pneuma::baker)
install(TARGETS pneuma-bake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The default learned model that ships with pneuma-bake (17.7 MB, too big to commit): learned at
# build time by the project's own pipeline (scripts/default-model.sh: synth 6 subjects, seed 1,
# then learn) into build/share/pneuma/, installed into share/pneuma/. `pneuma-bake demo` finds it
# there (beside its bin/ folder). Regenerated whenever pneuma-bake is relinked (about 30 s).
option(PNEUMA_BUILD_DEFAULT_MODEL "Learn the default model at build time (pneuma-bake demo uses it)" ON)
if(PNEUMA_BUILD_DEFAULT_MODEL)
  set(PNEUMA_DEFAULT_MODEL_DIR ${CMAKE_BINARY_DIR}/share/pneuma)
  add_custom_command(OUTPUT ${PNEUMA_DEFAULT_MODEL_DIR}/default_model.pnml
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/default-model.sh $<TARGET_FILE:pneuma-bake> ${PNEUMA_DEFAULT_MODEL_DIR}
    DEPENDS pneuma-bake ${PROJECT_SOURCE_DIR}/scripts/default-model.sh
    COMMENT "Learning the default model (synth 6 subjects + learn, about 30 s)" VERBATIM)
  add_custom_target(pneuma_default_model ALL DEPENDS ${PNEUMA_DEFAULT_MODEL_DIR}/default_model.pnml)
  install(FILES ${PNEUMA_DEFAULT_MODEL_DIR}/default_model.pnml DESTINATION ${CMAKE_INSTALL_DATADIR}/pneuma)
  install(DIRECTORY ${PNEUMA_DEFAULT_MODEL_DIR}/default_model_report DESTINATION ${CMAKE_INSTALL_DATADIR}/pneuma)
endif()
