// libFuzzer harness: glTF character import through tinygltf and Draco (import_character_from_memory
// as .gltf JSON and, when the bytes say so, GLB; external buffers refused), and the template
// importer's read_gltf_mesh on the same bytes as a file.
#include <cstdint>
#include <cstdlib>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/mesh_import.hpp"

#include "temp_file.hpp"

using namespace pneuma::baker;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const bool glb = size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
    Character c;
    if (import_character_from_memory({data, size}, glb ? "fuzz.glb" : "fuzz.gltf", "", ImportOptions{}, c)) {
        if (!validate_character(c)) std::abort();  // what the importer accepts must be consistent
    }
    TriMesh m;
    if (read_gltf_mesh(fuzz_write_file(glb ? "fuzz.glb" : "fuzz.gltf", data, size), m)) {
        for (const Triangle& t : m.triangles)
            for (uint32_t i : t)
                if (i >= m.positions.size()) std::abort();
    }
    return 0;
}
