// libFuzzer harness: the PLY reader (read_ply: ASCII and binary little-endian), which reads every
// corpus scan and template.
#include <cstdint>
#include <cstdlib>

#include "pneuma/baker/mesh_io.hpp"

#include "temp_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    pneuma::baker::PlyMesh m;
    if (pneuma::baker::read_ply(fuzz_write_file("fuzz.ply", data, size), m)) {
        if (m.vertices.size() % 3 || m.triangles.size() % 3) std::abort();
        for (uint32_t i : m.triangles)
            if (i >= m.vertices.size() / 3) std::abort();
    }
    return 0;
}
