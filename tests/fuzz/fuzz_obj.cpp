// libFuzzer harness: the two OBJ readers, character import (import_character_from_memory with an
// .obj name: normalisation, validation) and the template importer's read_obj_mesh.
#include <cstdint>
#include <cstdlib>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/mesh_import.hpp"

#include "temp_file.hpp"

using namespace pneuma::baker;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    Character c;
    if (import_character_from_memory({data, size}, "fuzz.obj", "", ImportOptions{}, c)) {
        if (!validate_character(c)) std::abort();  // what the importer accepts must be consistent
    }
    TriMesh m;
    if (read_obj_mesh(fuzz_write_file("fuzz.obj", data, size), TemplateImportOptions{}, m)) {
        for (const Triangle& t : m.triangles)
            for (uint32_t i : t)
                if (i >= m.positions.size()) std::abort();
    }
    return 0;
}
