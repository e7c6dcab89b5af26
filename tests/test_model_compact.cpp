// The compact .pnml (version 2, model_compact.hpp, docs/format.md "GBPK"): the committed golden
// v2 file decodes to the golden v1 model within the stated rounding, compaction keeps every entry
// within half a step with the fewest bits per triangle, and the reader refuses damaged GBPK
// sections with a message naming them.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "model_edit.hpp"
#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/model_compact.hpp"
#include "pneuma/baker/model_file.hpp"
#include "pneuma/pneuma.h"

using namespace pneuma::baker;

namespace {

const std::string kV1 = std::string(PNEUMA_TEST_DATA) + "/golden_v1.pnml";
const std::string kV2 = std::string(PNEUMA_TEST_DATA) + "/golden_v2.pnml";

LearnedModel read(const std::string& path, AlignedBytes* keep = nullptr) {
    AlignedBytes bytes;
    REQUIRE(read_file(path, bytes).ok());
    LearnedModel m;
    const Status s = read_model(bytes.span(), path, m);
    REQUIRE_MESSAGE(s.ok(), s.message());
    if (keep) *keep = std::move(bytes);
    return m;
}

// The bits an integer needs in two's complement, counted by brute force (not the writer's way).
uint32_t bits_for(int64_t q) {
    for (uint32_t w = 0; w <= 64; ++w)
        if (w == 0 ? q == 0 : (q >= -(int64_t(1) << (w - 1)) && q < (int64_t(1) << (w - 1)))) return w;
    return 65;
}

// The GBPK section of a written model.
std::span<const uint8_t> gbpk(const AlignedBytes& bytes) {
    pn_container c;
    REQUIRE(pn_container_open(bytes.data(), bytes.size(), PN_MAGIC_MODEL, PN_MODEL_VERSION, &c) == PN_OK);
    uint64_t size = 0;
    const uint8_t* p = (const uint8_t*)pn_container_section(&c, PN_SECTION_SHAPE_BASES_PACKED, &size);
    REQUIRE(p);
    return {p, size};
}

// golden v2 with its GBPK bytes changed by `edit` and the checksum made right.
template <class Edit>
Status read_edited_v2(Edit edit) {
    return pneuma_test::read_edited_model(kV2, PN_SECTION_SHAPE_BASES_PACKED, edit);
}

}  // namespace

// tests/data/golden_v2.pnml was written by
//   pneuma-bake compact tests/data/golden_v1.pnml --out tests/data/golden_v2.pnml
// Every later reader must load it; re-serializing it gives the same bytes.
TEST_CASE("golden v2 .pnml decodes: the golden v1 model with each entry within half a step, the same bytes again") {
    AlignedBytes v2_bytes;
    const LearnedModel v1 = read(kV1), v2 = read(kV2, &v2_bytes);
    pn_container c;
    REQUIRE(pn_container_open(v2_bytes.data(), v2_bytes.size(), PN_MAGIC_MODEL, PN_MODEL_VERSION, &c) == PN_OK);
    CHECK(c.header.version == 2);
    CHECK(pn_container_section(&c, PN_SECTION_SHAPE_BASES, nullptr) == nullptr);
    CHECK(v1.storage_bits == 0);
    CHECK(v2.storage_bits == 14);
    REQUIRE(v2.basis_count == v1.basis_count);
    REQUIRE(v2.bases.size() == v1.bases.size());
    const size_t n = v1.bases.size() / v1.basis_count;
    double worst = 0, moved = 0;
    for (uint32_t m = 0; m < v1.basis_count; ++m) {
        float big = 0;
        for (size_t i = 0; i < n; ++i) big = std::max(big, std::fabs(v1.bases[m * n + i]));
        CHECK(v2.basis_steps[m] == doctest::Approx(big / 8191.0).epsilon(1e-6));
        for (size_t i = 0; i < n; ++i) {
            const double e = std::fabs(double(v2.bases[m * n + i]) - v1.bases[m * n + i]);
            worst = std::max(worst, e / v2.basis_steps[m]);
            moved = std::max(moved, e);
        }
    }
    MESSAGE("largest change " << moved << ", " << worst << " steps");
    CHECK(worst <= 0.5 + 1e-3);
    CHECK(moved > 0);  // the golden file really is rounded
    // Everything but the components is the golden v1 model's.
    LearnedModel same = v1;
    same.bases = v2.bases;
    same.storage_bits = v2.storage_bits;
    same.basis_steps = v2.basis_steps;
    std::vector<uint8_t> a, b;
    REQUIRE(write_model(same, a).ok());
    REQUIRE(write_model(v2, b).ok());
    CHECK(std::equal(b.begin(), b.end(), v2_bytes.data(), v2_bytes.data() + v2_bytes.size()));
    CHECK(a == b);
    // The library's compaction of golden v1 gives the committed bytes too.
    LearnedModel again = v1;
    REQUIRE(compact_model(again, 14).ok());
    std::vector<uint8_t> c14;
    REQUIRE(write_model(again, c14).ok());
    CHECK(c14 == b);
    // And BreathSCAPE's breathing displacement (v = 1 L against v = 0) on it moves by less than
    // 0.1% of its size: the entries moved by at most 6.1e-5 of their component's largest.
    BreathScape s1, s2;
    REQUIRE(s1.init(v1).ok());
    REQUIRE(s2.init(v2).ok());
    BreathParams p;
    std::vector<double> rest, x1, x2;
    s1.reconstruct(p, rest);
    p.v = 1.0;
    s1.reconstruct(p, x1);
    s2.reconstruct(p, x2);
    REQUIRE(x1.size() == x2.size());
    double dx = 0, breath = 0;
    for (size_t i = 0; i < x1.size(); ++i) dx = std::max(dx, std::fabs(x1[i] - x2[i])), breath = std::max(breath, std::fabs(x1[i] - rest[i]));
    MESSAGE("BreathSCAPE at v = 1 L: largest coordinate change " << dx * 1e3 << " mm of a " << breath * 1e3 << " mm breathing displacement");
    CHECK(dx < 1e-3 * breath);
}

TEST_CASE("compact storage: every entry within half a step, the fewest bits per triangle, read back exactly, stable") {
    LearnedModel base = read(kV1);
    const size_t M = base.basis_count, F = base.mesh.triangle_count(), n = F * 9;
    // Entries the rounding must handle: a component that is all zero, one whose largest entry is
    // negative, one with a single large entry over tiny ones, and random values.
    uint64_t state = 99;
    auto uniform = [&]() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) / double(1ull << 53) * 2 - 1;
    };
    for (size_t i = 0; i < n; ++i) {
        base.bases[0 * n + i] = 0.f;
        base.bases[1 * n + i] = float(uniform() * 0.01);
        base.bases[2 * n + i] = float(uniform() * 1e-6);
        base.bases[3 * n + i] = float(uniform() * std::pow(10.0, -4 * std::fabs(uniform())));
    }
    base.bases[1 * n + 17] = -0.05f;
    base.bases[2 * n + 5] = 0.3f;
    for (uint32_t bits : {2u, 3u, 8u, 14u, 16u}) {
        CAPTURE(bits);
        LearnedModel m = base;
        CompactReport rep;
        REQUIRE(compact_model(m, bits, &rep).ok());
        const double qmax = double((1 << (bits - 1)) - 1);
        for (size_t k = 0; k < M; ++k) {
            float big = 0;
            for (size_t i = 0; i < n; ++i) big = std::max(big, std::fabs(base.bases[k * n + i]));
            const double step = m.basis_steps[k];
            if (big > 0) CHECK(step == doctest::Approx(big / qmax).epsilon(1e-6));
            for (size_t i = 0; i < n; ++i) {
                const double q = m.bases[k * n + i] / step;
                REQUIRE(std::fabs(q - std::round(q)) <= std::fabs(q) * 2.4e-7 + 1e-9);  // a multiple of the step (float product)
                REQUIRE(std::fabs(q) <= qmax + 1e-3);
                REQUIRE(std::fabs(double(m.bases[k * n + i]) - base.bases[k * n + i]) <= step * (0.5 + 1e-4));
            }
        }
        CHECK(rep.max_relative_error <= 0.5 / qmax * (1 + 1e-4));
        // Written and read back: the same floats, and the widths are the fewest that hold each triangle.
        std::vector<uint8_t> bytes;
        REQUIRE(write_model(m, bytes).ok());
        AlignedBytes img(bytes.data(), bytes.size());
        LearnedModel back;
        const Status s = read_model(img.span(), "compact.pnml", back);
        REQUIRE_MESSAGE(s.ok(), s.message());
        CHECK(back.storage_bits == bits);
        CHECK(std::memcmp(back.bases.data(), m.bases.data(), n * M * 4) == 0);
        const std::span<const uint8_t> sec = gbpk(img);
        CHECK(sec.size() == rep.packed_bytes);
        const uint8_t* widths = sec.data() + 16 + 4 * M;
        uint64_t zero_triangles = 0;
        for (size_t b = 0; b < M * F; ++b) {
            uint32_t need = 0;
            for (int j = 0; j < 9; ++j) need = std::max(need, bits_for(std::llround(m.bases[b * 9 + j] / m.basis_steps[b / F])));
            REQUIRE(widths[b] == need);
            zero_triangles += need == 0;
        }
        CHECK(zero_triangles >= F);  // component 0 takes no bits
        // Compacting again with the same bits changes nothing.
        LearnedModel twice = back;
        REQUIRE(compact_model(twice, bits).ok());
        std::vector<uint8_t> again;
        REQUIRE(write_model(twice, again).ok());
        CHECK(again == bytes);
    }
    LearnedModel m = base;
    CHECK(!compact_model(m, 1).ok());
    CHECK(!compact_model(m, 17).ok());
    m.bases[3] = std::nanf("");
    CHECK(compact_model(m, 14).message().find("NaN") != std::string::npos);
}

TEST_CASE("the .pnml reader refuses a damaged GBPK section with a message naming it") {
    auto put32 = [](uint8_t* p, size_t off, uint32_t v) { std::memcpy(p + off, &v, 4); };
    auto putf = [](uint8_t* p, size_t off, float v) { std::memcpy(p + off, &v, 4); };
    const LearnedModel v2 = read(kV2);
    const size_t M = v2.basis_count, F = v2.mesh.triangle_count();
    auto fails = [](const Status& s, const char* what) {
        CHECK_MESSAGE(!s.ok(), what);
        CHECK_MESSAGE(s.message().find("GBPK") != std::string::npos, s.message());
        CHECK_MESSAGE(s.message().find(what) != std::string::npos, s.message());
    };
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { put32(p, 0, 1); }), "bits");
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { put32(p, 0, 17); }), "bits");
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { put32(p, 8, 1); }), "reserved");
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { putf(p, 16, 0.f); }), "step");
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { putf(p, 20, std::nanf("")); }), "step");
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { putf(p, 16, 1e36f); }), "step");  // x 2^13 overflows
    fails(read_edited_v2([&](uint8_t* p, uint64_t) { p[16 + 4 * M + 7] = 15; }), "width");
    // One triangle wider than written: the stream is too short for the widths.
    fails(read_edited_v2([&](uint8_t* p, uint64_t) {
              uint8_t* w = p + 16 + 4 * M;
              for (size_t b = 0; b < M * F; ++b)
                  if (w[b] < 14) {
                      ++w[b];
                      break;
                  }
          }),
          "expected from its widths");
    // Fill bits after the last entry.
    {
        AlignedBytes bytes;
        REQUIRE(read_file(kV2, bytes).ok());
        const std::span<const uint8_t> sec = gbpk(bytes);
        uint64_t total = 0;
        for (size_t b = 0; b < M * F; ++b) total += 9 * sec[16 + 4 * M + b];
        REQUIRE(total % 8 != 0);  // the golden file has fill bits to damage
        fails(read_edited_v2([&](uint8_t* p, uint64_t size) { p[size - 1] |= 0x80; }), "padding");
    }
    // Random single-bit damage anywhere in GBPK: a clear error or a valid model, never a crash.
    uint64_t state = 4242;
    for (int k = 0; k < 200; ++k) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        const uint64_t r = state >> 16;
        const Status s = read_edited_v2([&](uint8_t* p, uint64_t size) { p[r % size] ^= uint8_t(1u << (r >> 40) % 8); });
        if (!s.ok()) CHECK(s.message().rfind("edited.pnml", 0) == 0);
    }
}
