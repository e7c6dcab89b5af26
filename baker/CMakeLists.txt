# pneuma::baker_core: asset writers and readers that need only nlohmann-json (header-only),
# so the runtime tests can be cross-built for AArch64 with nothing but the standard library.
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
add_library(pneuma_baker_core STATIC
  io.cpp container_writer.cpp baked_writer.cpp info.cpp synthetic_asset.cpp
  clip_table.cpp clip_columns.cpp clip_clock.cpp clip_signal.cpp clip_evidence.cpp clip_gas.cpp clip_import.cpp
  clip_fit.cpp clip_writer.cpp clip_anim.cpp
  template_mesh.cpp model_file.cpp model_compact.cpp)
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

add_library(pneuma_baker STATIC clip_gltf.cpp
  mesh.cpp remesh.cpp implicit_body.cpp body_template.cpp render.cpp shape_space.cpp breathing.cpp
  synth_corpus.cpp mesh_import.cpp gltf_mesh_read.cpp pictures.cpp
  shape_fitter.cpp breathscape.cpp learn.cpp training_report.cpp svg.cpp mesh_io.cpp corpus_dir.cpp
  tinygltf_impl.cpp gltf_import.cpp obj_import.cpp character_import.cpp character_orientation.cpp joint_map.cpp joint_structure.cpp
  gltf_export.cpp gltf_animations.cpp morph_targets.cpp preview.cpp
  bake/bake.cpp bake/model_view.cpp bake/classes.cpp bake/align.cpp bake/fit.cpp bake/bases.cpp bake/transfer.cpp
  bake/surface.cpp bake/calibrate.cpp bake/normals.cpp bake/compress.cpp bake/pose_map.cpp bake/write.cpp bake/fidelity.cpp bake/report.cpp
  bake/files.cpp bake/closest_point.cpp poisson.cpp synthetic_model.cpp learned_view.cpp bake_clip.cpp demo.cpp studio.cpp)
add_library(pneuma::baker ALIAS pneuma_baker)
# tinygltf is compiled here (tinygltf_impl.cpp) with Draco decoding, not Debian's libtinygltf
# (built without Draco); Draco is the shared library (the static one carries its own tinygltf,
# see TOOLCHAIN.md). Every user of tinygltf types includes baker/tinygltf_include.hpp.
target_link_libraries(pneuma_baker PUBLIC pneuma::baker_core Threads::Threads draco::draco
  PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen glm::glm PkgConfig::STB)
target_compile_options(pneuma_baker PRIVATE -Wall -Wextra)

# Its command line is CLI11's (header-only): subcommands, --help per subcommand, typed options
# with defaults and checks.
find_package(CLI11 CONFIG REQUIRED)
add_executable(pneuma-bake tool/main.cpp tool/command_line.cpp tool/cmd_info.cpp tool/cmd_clip.cpp tool/cmd_breath.cpp
  tool/cmd_synth.cpp tool/cmd_render.cpp tool/cmd_learn.cpp tool/cmd_reconstruct.cpp
  tool/cmd_preview.cpp tool/cmd_bake.cpp tool/cmd_demo.cpp tool/cmd_studio.cpp tool/cmd_compact.cpp)
target_link_libraries(pneuma-bake PRIVATE pneuma::baker CLI11::CLI11)
install(TARGETS pneuma-bake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The default learned model that ships with pneuma-bake: committed in baker/data/ (7.3 MB, .pnml
# version 2 with packed components, made by scripts/default-model.sh from the paper-scale synthetic
# corpus; the test "default model: ..." checks that the script reproduces it byte for byte). The
# target pneuma_default_model (built with pneuma-bake) copies it into build/share/pneuma/, so that
# the build tree has the install's layout; it is installed into share/pneuma/. pneuma-bake finds
# it at ../share/pneuma/ beside its bin/ folder (docs/default-model.md).
set(PNEUMA_DEFAULT_MODEL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
file(GLOB _default_model_files RELATIVE ${PNEUMA_DEFAULT_MODEL_DIR} CONFIGURE_DEPENDS
  ${PNEUMA_DEFAULT_MODEL_DIR}/default_model.pnml ${PNEUMA_DEFAULT_MODEL_DIR}/default_model_report/*)
set(_default_model_copies)
foreach(_f IN LISTS _default_model_files)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/share/pneuma/${_f}
    COMMAND ${CMAKE_COMMAND} -E copy ${PNEUMA_DEFAULT_MODEL_DIR}/${_f} ${CMAKE_BINARY_DIR}/share/pneuma/${_f}
    DEPENDS ${PNEUMA_DEFAULT_MODEL_DIR}/${_f} VERBATIM)
  list(APPEND _default_model_copies ${CMAKE_BINARY_DIR}/share/pneuma/${_f})
endforeach()
add_custom_target(pneuma_default_model ALL DEPENDS ${_default_model_copies})
add_dependencies(pneuma-bake pneuma_default_model)
install(FILES ${PNEUMA_DEFAULT_MODEL_DIR}/default_model.pnml DESTINATION ${CMAKE_INSTALL_DATADIR}/pneuma)
install(DIRECTORY ${PNEUMA_DEFAULT_MODEL_DIR}/default_model_report DESTINATION ${CMAKE_INSTALL_DATADIR}/pneuma)
