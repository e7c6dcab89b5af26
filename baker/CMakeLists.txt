# pneuma::baker_core: asset writers and readers that need only nlohmann-json (header-only),
# so the runtime tests can be cross-built for AArch64 with nothing but the standard library.
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
add_library(pneuma_baker_core STATIC
  io.cpp container_writer.cpp baked_writer.cpp info.cpp synthetic_asset.cpp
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

add_library(pneuma_baker STATIC baker.cpp
  shape_fitter.cpp breathscape.cpp learn.cpp training_report.cpp svg.cpp mesh_io.cpp corpus_dir.cpp)
find_package(Threads REQUIRED)
add_library(pneuma::baker ALIAS pneuma_baker)
target_link_libraries(pneuma_baker PUBLIC pneuma::baker_core Threads::Threads PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen glm::glm)
target_compile_options(pneuma_baker PRIVATE -Wall -Wextra)

add_executable(pneuma-bake tool/main.cpp tool/cmd_info.cpp tool/cmd_learn.cpp tool/cmd_reconstruct.cpp)
target_link_libraries(pneuma-bake PRIVATE pneuma::baker)
install(TARGETS pneuma-bake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
