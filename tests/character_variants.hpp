// Characters nobody here made, and variants of them the tests generate (other units, other up
// axes, several primitives, clothes, Draco, an open neck), for the real-character tests and the
// figures in docs/characters.md. The variants are written by code of the tests' own (OBJ text,
// a minimal GLB writer, Debian's draco_transcoder), not by the baker's writers, and each keeps
// the positions it wrote and the true frame, so that a test can measure the result in the
// file's own units and axes.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pneuma::test {

struct TestCharacter {
    std::string name;  // label in tables
    std::string path;  // the file to import
    std::string what;  // one line: format, units, up axis, primitives
    // The file's own positions in the importer's flattened vertex order, and the true frame:
    // normalised (metres, Y up, +Z forward) = R * file / units_per_m, R row-major. Empty
    // file_xyz: measure in the importer's normalised frame (skinned characters from
    // ../shared/data, whose frame the skeleton decides; Draco, which reorders vertices).
    std::vector<float> file_xyz;
    double units_per_m = 1;
    std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
    // Triangles (flattened indices) of the body surface to measure: the body without clothes or
    // accessories. Empty: every triangle.
    std::vector<uint32_t> body_triangles;
    // Triangles of the whole figure the fitted template should resemble (the body and separate
    // body parts such as a head, not clothes). Empty: body_triangles.
    std::vector<uint32_t> shape_triangles;
    bool has_head = true;  // false for a character without a head (none of the variants today)
};

// The MakeHuman hm08 base mesh's body proper (data/README.md: vertices 0-13379, group `body`,
// quads split into triangles), metres, Y up, +Z forward. Empty when ../shared/data is absent.
struct SimpleMesh {
    std::vector<float> xyz;
    std::vector<uint32_t> tri;
};
SimpleMesh read_makehuman_body(const std::string& shared_data, SimpleMesh* tights = nullptr);

// Writes every variant into `dir` and returns them (the shared characters first). Characters
// whose source is absent are left out; `missing` (optional) names them.
std::vector<TestCharacter> make_test_characters(const std::string& shared_data, const std::string& dir,
                                                std::vector<std::string>* missing = nullptr);

// Normalised-frame delta (metres) -> file-frame delta (file units), with the true frame.
std::vector<float> to_file_frame(const TestCharacter& c, const std::vector<float>& normalised_delta);

}  // namespace pneuma::test
