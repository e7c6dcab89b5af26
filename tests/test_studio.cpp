// pneuma-bake studio (write_studio): what it refuses, and what it writes for an OBJ character
// (converted to GLB for the page): the manifest, and maps that take each breathing vertex's delta
// from the asset's frame into the mesh space of the GLB the page loads (checked against that GLB
// read back by the importer). The page itself is checked in chromium (tests/studio_browser_check.mjs).
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "pneuma/baker/baked_writer.hpp"
#include "pneuma/baker/character.hpp"
#include "pneuma/baker/gltf_export.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/studio.hpp"
#include "pneuma/baker/synthetic_asset.hpp"
#include "pneuma/pneuma.h"
#include "temp_dir.hpp"

namespace pb = pneuma::baker;

namespace {

// A synthetic asset (500 vertices in rings of 100) and an OBJ of its rest positions, tilted and in
// centimetres so that the map into mesh space is not the identity.
struct Pair {
    std::string asset, character;
};
Pair make_pair(const pneuma_test::TempDir& dir) {
    pb::SyntheticAssetOptions o;
    o.vertex_count = 500;
    o.basis_count = 4;
    o.normals = true;
    std::vector<float> rest;
    const pb::RawBaked raw = pb::make_synthetic_baked(o, &rest);
    std::vector<uint8_t> bytes;
    REQUIRE(pb::write_baked(raw, {}, bytes));
    Pair p{dir / "hero.pnb", dir / "hero.obj"};
    REQUIRE(pb::write_file_atomic(p.asset, std::span<const uint8_t>(bytes)));
    std::ofstream obj(p.character);
    for (size_t v = 0; v < rest.size() / 3; ++v)  // Y up in centimetres
        obj << "v " << 100 * rest[v * 3] << " " << 100 * rest[v * 3 + 1] << " " << 100 * rest[v * 3 + 2] << "\n";
    for (uint32_t r = 0; r + 1 < 5; ++r)
        for (uint32_t i = 0; i < 100; ++i) {
            const uint32_t a = r * 100 + i + 1, b = r * 100 + (i + 1) % 100 + 1, c = a + 100, d = b + 100;
            obj << "f " << a << " " << b << " " << d << "\nf " << a << " " << d << " " << c << "\n";
        }
    return p;
}

std::string page_dir(const pneuma_test::TempDir& dir) {
    const std::string page = dir / "page";
    std::filesystem::create_directories(page);
    for (int i = 0; pb::kStudioPageFiles[i]; ++i)
        std::ofstream(page + "/" + pb::kStudioPageFiles[i]) << "<!-- " << pb::kStudioPageFiles[i] << " {{THREE}} -->\n";
    return page;
}

}  // namespace

TEST_CASE("studio: refuses a missing page, a character of another vertex count, a bad asset or clip, a Draco GLB") {
    pneuma_test::TempDir dir("pneuma-studio");
    const Pair p = make_pair(dir);
    pb::StudioOptions o;
    o.asset = p.asset;
    o.character = p.character;
    o.out = dir / "out";
    o.page_dir = dir / "no-page";
    pb::StudioResult r;
    pb::Status s = pb::write_studio(o, r);
    REQUIRE(!s);
    CHECK(s.message().find("PNEUMA_BUILD_WASM") != std::string::npos);
    CHECK(s.message().find("no-page/index.html") != std::string::npos);
    o.page_dir = page_dir(dir);
    {
        std::ofstream obj(dir / "small.obj");
        obj << "v 0 0 0\nv 0 1 0\nv 1 0 0\nf 1 2 3\n";
    }
    o.character = dir / "small.obj";
    s = pb::write_studio(o, r);
    REQUIRE(!s);
    CHECK(s.message().find("hero.pnb has 500 vertices but") != std::string::npos);
    CHECK(s.message().find("small.obj has 3") != std::string::npos);
    o.character = p.character;
    o.asset = dir / "hero.obj";
    s = pb::write_studio(o, r);
    REQUIRE(!s);
    CHECK(s.message().find("not a valid baked asset") != std::string::npos);
    o.asset = p.asset;
    o.clip = p.asset;
    s = pb::write_studio(o, r);
    REQUIRE(!s);
    CHECK(s.message().find("hero.pnb: not a valid breath clip") != std::string::npos);
    o.clip.clear();
    {  // the same character as a Draco-compressed GLB: the bake reads it, the page could not
        pb::Character ch;
        REQUIRE(pb::import_character(p.character, {}, ch));
        pb::GltfScene scene;
        scene.character = &ch;
        pb::GltfExportOptions go;
        go.draco = true;
        std::vector<uint8_t> glb;
        REQUIRE(pb::write_character_gltf(scene, go, glb));
        REQUIRE(pb::write_file_atomic(dir / "draco.glb", std::span<const uint8_t>(glb)));
    }
    o.character = dir / "draco.glb";
    s = pb::write_studio(o, r);
    REQUIRE(!s);
    CHECK(s.message().find("draco.glb uses KHR_draco_mesh_compression") != std::string::npos);
    CHECK(!std::filesystem::exists(dir / "out"));  // nothing written before the inputs are checked
}

TEST_CASE("studio: an OBJ character goes as a GLB, with maps into that GLB's mesh space") {
    pneuma_test::TempDir dir("pneuma-studio");
    const Pair p = make_pair(dir);
    pb::StudioOptions o;
    o.asset = p.asset;
    o.character = p.character;
    o.out = dir / "out";
    o.page_dir = page_dir(dir);
    o.three_path = "../node_modules/three";
    pb::StudioResult r;
    REQUIRE(pb::write_studio(o, r));
    for (int i = 0; pb::kStudioPageFiles[i]; ++i) CHECK(std::filesystem::is_regular_file(o.out + "/" + pb::kStudioPageFiles[i]));
    std::ifstream html(o.out + "/index.html");
    const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
    CHECK(page.find("../node_modules/three") != std::string::npos);
    CHECK(page.find("{{THREE}}") == std::string::npos);

    pb::AlignedBytes json_bytes;
    REQUIRE(pb::read_file(o.out + "/studio.json", json_bytes));
    const nlohmann::json m = nlohmann::json::parse(std::string((const char*)json_bytes.data(), json_bytes.size()));
    CHECK(m["character"] == "character.glb");
    CHECK(m["vertex_count"] == 500);
    REQUIRE(m["primitives"].size() == 1);
    CHECK(m["primitives"][0]["vertex_count"] == 500);
    CHECK(m["primitives"][0]["node"].get<int>() >= 0);
    CHECK(m["frame"]["scale"].get<double>() == doctest::Approx(0.01));

    // The GLB the page loads, read back: each map times that file's mesh -> normalised map is the identity.
    pb::Character ch;
    REQUIRE(pb::import_character(o.out + "/character.glb", {}, ch));
    REQUIRE(ch.vertex_count() == 500);
    pb::AlignedBytes asset, maps;
    REQUIRE(pb::read_file(o.out + "/asset.pnb", asset));
    REQUIRE(pb::read_file(o.out + "/studio_maps.bin", maps));
    pn_baked baked;
    REQUIRE(pn_baked_load(asset.data(), asset.size(), &baked) == PN_OK);
    const uint32_t A = pn_baked_affected_count(&baked);
    REQUIRE(A > 0);
    REQUIRE(maps.size() == size_t(A) * 18 * sizeof(float));
    std::vector<uint32_t> idx(A);
    pn_baked_affected_indices(&baked, idx.data(), A);
    const float* M = (const float*)maps.data();
    double worst = 0;
    for (uint32_t j = 0; j < A; ++j) {
        const float* L = &ch.to_normalised[size_t(idx[j]) * 9];
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) {
                double x = 0;  // (L * M_j)[r][c], column-major
                for (int k = 0; k < 3; ++k) x += (double)L[k * 3 + r] * M[18 * j + c * 3 + k];
                worst = std::max(worst, std::fabs(x - (r == c ? 1.0 : 0.0)));
            }
    }
    CHECK(worst < 1e-5);
    CHECK(M[0] == doctest::Approx(100.0));  // metres -> centimetres
}
