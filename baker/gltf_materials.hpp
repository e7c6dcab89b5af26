// A glTF character's materials, textures, samplers and images as tinygltf read them, kept on the
// Character (Character::gltf_materials) so the glTF writer can carry them to the output
// unchanged. Private to the baker: only gltf_import.cpp and gltf_export.cpp see tinygltf types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tinygltf_include.hpp"

namespace pneuma::baker::detail {

struct GltfMaterialSet {
    std::vector<tinygltf::Material> materials;
    std::vector<tinygltf::Texture> textures;
    std::vector<tinygltf::Sampler> samplers;
    // images[i]: name, extras and extensions as read; its encoded bytes (PNG, JPEG, KTX2, WebP:
    // never decoded) in image_bytes[i] with MIME type image_mime[i], written into the output's
    // buffer. Empty bytes: an external image that could not be read; its uri is written as given.
    std::vector<tinygltf::Image> images;
    std::vector<std::vector<uint8_t>> image_bytes;
    std::vector<std::string> image_mime;
    // The file's material and texture extensions (KHR_materials_*, KHR_texture_*, EXT_texture_*,
    // EXT_meshopt is not one), declared again in the output.
    std::vector<std::string> extensions_used, extensions_required;
};

// MIME type of encoded image bytes from their signature ("" when unknown).
std::string image_mime_of(const std::vector<uint8_t>& bytes);

}  // namespace pneuma::baker::detail
