// Preview: the character as the runtime deforms it at (s, v), for artists and for checking.
#pragma once

#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/status.hpp"
#include "pneuma/pneuma.h"

namespace pneuma::baker {

struct PreviewOptions {
    float s = 0.5f, v = 0.f;
    bool normals = true;  // add the normal deltas when the asset has them
};

// Deformed positions (and normals) of every flattened vertex in the normalised frame:
// rest + sum_m w_m(s, v) U_m through pn_weights and pn_evaluate, exactly as an engine would.
// Fails naming both files when the asset's vertex_count differs from the character's.
Status deform_character(const Character& c, const pn_baked& baked, const PreviewOptions& options,
                        std::vector<float>& positions, std::vector<float>* normals);

// Loads the asset and the character, deforms it and writes `out_path` (.obj or .glb/.gltf)
// through write_file_atomic, in the character's original frame. glTF output keeps the
// character's own animations as write_character_gltf does (its notes go to `notes`).
Status preview_to_file(const std::string& asset_path, const std::string& character_path, const std::string& out_path,
                       const PreviewOptions& options, const ImportOptions& import_options = {},
                       std::vector<std::string>* notes = nullptr);

}  // namespace pneuma::baker
