// Triangle mesh files for the learner and reconstruct: PLY (ASCII and binary little-endian
// read, binary written) and OBJ (written).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct PlyMesh {
    std::vector<float> vertices;      // x, y, z per vertex
    std::vector<uint32_t> triangles;  // 3 per face (faces must be triangles)
};

// Reads `path`: element vertex with float/double x, y, z (other properties skipped), optional
// element face with a list of vertex indices. Errors name the file and the offending line/field.
Status read_ply(const std::string& path, PlyMesh& out);

// Writes a binary little-endian PLY (float x y z; uchar/int face lists), crash-safely.
Status write_ply(const std::string& path, const std::vector<float>& vertices, const std::vector<uint32_t>& triangles);

// Writes a Wavefront OBJ (v lines, then f lines, 1-based), crash-safely.
Status write_obj(const std::string& path, const std::vector<double>& vertices, const std::vector<uint32_t>& triangles,
                 const std::string& comment = "");

}  // namespace pneuma::baker
