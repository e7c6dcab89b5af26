// A clip resampled into glTF morph-weight keyframes for a baked character: per-basis weights
// equal pn_weights at the clip's (s, v), and the collapsed A/B pair reproduces the full
// evaluation. (The tinygltf animation itself: test_clip_gltf_write.cpp.)
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "clip_support.hpp"
#include "support.hpp"

using namespace pneuma_test;
namespace pb = pneuma::baker;

TEST_CASE("clip -> morph target weights keyframes") {
    Asset asset;
    pb::SyntheticAssetOptions so;
    so.vertex_count = 600;
    so.basis_count = 6;
    so.s_knots = 5;
    REQUIRE(build(asset, so));
    ClipAsset c;
    REQUIRE(procedural_clip(c, PN_BREATH_REST, 12.f));

    pb::MorphWeightsOptions o;
    o.fps = 24;
    pb::MorphWeightsAnimation anim;
    REQUIRE(pb::clip_morph_weights(c.clip, asset.baked, o, anim));
    const double d = pn_clip_duration(&c.clip);
    REQUIRE(anim.times.size() == (size_t)std::ceil(d * 24 - 1e-9) + 1);
    CHECK(anim.times.front() == 0.f);
    CHECK(anim.times.back() == doctest::Approx(d));
    for (size_t f = 1; f < anim.times.size(); ++f) CHECK(anim.times[f] > anim.times[f - 1]);
    CHECK(anim.target_count == 6);
    REQUIRE(anim.weights.size() == anim.times.size() * 6);
    double worst = 0;
    for (size_t f = 0; f < anim.times.size(); ++f) {
        float v, s, w[6];
        pn_clip_sample(&c.clip, anim.times[f], 0, nullptr, &v, &s);
        REQUIRE(pn_weights(&asset.baked, s, v - c.clip.info->rest_level_l, w, 6) == PN_OK);
        for (int m = 0; m < 6; ++m) worst = std::max(worst, (double)std::fabs(w[m] - anim.weights[f * 6 + m]));
    }
    // Equal up to float rounding: compilers may fuse multiply-adds differently in the cursor
    // and cursor-free sampling paths (GCC does on AArch64: -ffp-contract=fast).
    MESSAGE("keyframe weights vs pn_weights at the sampled (s, v): " << worst);
    CHECK(worst <= 1e-6);

    // Collapsed: two targets A(s), B(s) with weights (1, v) give the same deltas as the full set.
    o.collapsed = true;
    o.share = 0.4f;
    pb::MorphWeightsAnimation ab;
    REQUIRE(pb::clip_morph_weights(c.clip, asset.baked, o, ab));
    CHECK(ab.target_count == 2);
    const uint32_t n = pn_baked_affected_count(&asset.baked);
    REQUIRE(ab.target_a.size() == (size_t)n * 3);
    REQUIRE(ab.affected.size() == n);
    std::vector<float> full((size_t)n * 3), coll((size_t)n * 3);
    double worst_m = 0;
    for (size_t f = 0; f < ab.times.size(); f += 7) {
        CHECK(ab.weights[f * 2] == 1.f);
        const float v = ab.weights[f * 2 + 1];
        float w[6];
        REQUIRE(pn_weights(&asset.baked, 0.4f, v, w, 6) == PN_OK);
        REQUIRE(pn_evaluate_sparse(&asset.baked, w, 6, 0, full.data(), 12, n) == PN_OK);
        for (size_t i = 0; i < coll.size(); ++i) coll[i] = ab.target_a[i] * ab.weights[f * 2] + ab.target_b[i] * v;
        for (size_t i = 0; i < coll.size(); ++i) worst_m = std::max(worst_m, (double)std::fabs(coll[i] - full[i]));
    }
    MESSAGE("collapsed A + v B vs full evaluation: " << worst_m * 1000 << " mm");
    CHECK(worst_m < 1e-6);
    // Refusals
    o.share = -1.f;
    CHECK(!pb::clip_morph_weights(c.clip, asset.baked, o, ab));
    o.collapsed = false;
    o.k = 99;
    CHECK(!pb::clip_morph_weights(c.clip, asset.baked, o, ab));
}
