// Hostile bytes: truncation at every position, every header field corrupted, random bit
// flips, and structurally wrong sections behind a valid checksum. Each is rejected with the
// right code; none may crash (this suite also runs under ASan + UBSan).
#include <doctest/doctest.h>

#include <cstring>
#include <random>

#include "pneuma/baker/container_writer.hpp"
#include "support.hpp"

using namespace pneuma_test;

namespace {

std::vector<uint8_t> small_asset() {
    pneuma::baker::SyntheticAssetOptions o;
    o.vertex_count = 100;
    o.basis_count = 3;
    o.s_knots = 3;
    o.joint_count = 2;
    const auto raw = pneuma::baker::make_synthetic_baked(o);
    std::vector<uint8_t> out;
    REQUIRE(pneuma::baker::write_baked(raw, {}, out));
    return out;
}

pn_result load(const std::vector<uint8_t>& bytes, size_t size) {
    pneuma::baker::AlignedBytes b(bytes.data(), size);
    pn_baked baked;
    const pn_result r = pn_baked_load(b.data(), size, &baked);
    if (r != PN_OK) CHECK(baked.info == nullptr);  // zeroed on failure
    return r;
}

void reseal(std::vector<uint8_t>& b) {
    pn_file_header h;
    std::memcpy(&h, b.data(), sizeof(h));
    h.checksum = pn_crc32(0, b.data() + PN_HEADER_SIZE, b.size() - PN_HEADER_SIZE);
    std::memcpy(b.data(), &h, sizeof(h));
}

// Rebuilds an asset with one section's bytes replaced (and a correct checksum).
std::vector<uint8_t> with_section(const std::vector<uint8_t>& good, uint32_t kind,
                                  void (*edit)(std::vector<uint8_t>& section)) {
    pneuma::baker::AlignedBytes b(good.data(), good.size());
    pn_container c;
    REQUIRE(pn_container_open(b.data(), b.size(), PN_MAGIC_BAKED, 1, &c) == PN_OK);
    pneuma::baker::ContainerWriter w;
    for (uint32_t i = 0; i < c.header.section_count; ++i) {
        const pn_section_entry& e = c.sections[i];
        std::vector<uint8_t> s(b.data() + e.offset, b.data() + e.offset + e.size);
        if (e.kind == kind) edit(s);
        w.add(e.kind, s);
    }
    return w.finish(PN_MAGIC_BAKED, 1);
}

template <class T>
void poke(std::vector<uint8_t>& s, size_t offset, T value) {
    std::memcpy(s.data() + offset, &value, sizeof(T));
}

}  // namespace

TEST_CASE("the small asset is valid") {
    const auto good = small_asset();
    CHECK(load(good, good.size()) == PN_OK);
}

TEST_CASE("truncation at every byte position is rejected") {
    const auto good = small_asset();
    for (size_t n = 0; n < good.size(); ++n) {
        const pn_result r = load(good, n);
        CHECK(r != PN_OK);
        if (n >= PN_HEADER_SIZE) CHECK(r == PN_ERROR_TRUNCATED);
    }
}

TEST_CASE("every header field corrupted") {
    const auto good = small_asset();
    auto bad = good;
    bad[0] = 'X';
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_MAGIC);
    bad = good;
    poke<uint32_t>(bad, 4, 2);
    CHECK(load(bad, bad.size()) == PN_ERROR_UNSUPPORTED_VERSION);
    bad = good;
    poke<uint32_t>(bad, 4, 0);
    CHECK(load(bad, bad.size()) == PN_ERROR_UNSUPPORTED_VERSION);
    bad = good;
    poke<uint64_t>(bad, 8, good.size() + 16);
    CHECK(load(bad, bad.size()) == PN_ERROR_TRUNCATED);
    bad = good;
    poke<uint64_t>(bad, 8, 40);  // total smaller than the section table
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_HEADER);
    bad = good;
    poke<uint32_t>(bad, 16, 64);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_HEADER);
    bad = good;
    poke<uint32_t>(bad, 20, 1000);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_HEADER);
    bad = good;
    poke<uint32_t>(bad, 24, 0x12345678);
    CHECK(load(bad, bad.size()) == PN_ERROR_CHECKSUM);
    bad = good;
    poke<uint32_t>(bad, 28, 1);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_HEADER);
    // section count lowered: a required section disappears behind a valid checksum
    bad = good;
    poke<uint32_t>(bad, 20, 1);
    reseal(bad);
    CHECK(load(bad, bad.size()) == PN_ERROR_MISSING_SECTION);
    // each section-table field
    for (uint32_t e = 0; e < 6; ++e) {
        const size_t at = PN_HEADER_SIZE + e * PN_SECTION_ENTRY_SIZE;
        bad = good;
        poke<uint64_t>(bad, at + 8, 8);  // misaligned offset
        reseal(bad);
        CHECK(load(bad, bad.size()) == PN_ERROR_BAD_SECTION);
        bad = good;
        poke<uint64_t>(bad, at + 16, uint64_t(1) << 40);  // size beyond file
        reseal(bad);
        CHECK(load(bad, bad.size()) == PN_ERROR_BAD_SECTION);
        bad = good;
        poke<uint64_t>(bad, at + 24, 1);  // reserved
        reseal(bad);
        CHECK(load(bad, bad.size()) == PN_ERROR_BAD_SECTION);
        bad = good;
        poke<uint32_t>(bad, at + 4, 0);  // section version 0
        reseal(bad);
        CHECK(load(bad, bad.size()) == PN_ERROR_BAD_SECTION);
    }
    // duplicated kind
    bad = good;
    std::memcpy(bad.data() + PN_HEADER_SIZE + PN_SECTION_ENTRY_SIZE, bad.data() + PN_HEADER_SIZE, 4);
    reseal(bad);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_SECTION);
}

TEST_CASE("random bit flips are rejected, never crash") {
    const auto good = small_asset();
    std::mt19937 rng(1234);
    int rejected = 0;
    const int trials = 3000;
    for (int t = 0; t < trials; ++t) {
        auto bad = good;
        const int flips = 1 + t % 4;
        for (int f = 0; f < flips; ++f) bad[rng() % bad.size()] ^= (uint8_t)(1u << (rng() % 8));
        if (load(bad, bad.size()) != PN_OK) ++rejected;
    }
    CHECK(rejected == trials);  // CRC-32 detects every 1..4-bit error in files this small
    // and with the checksum recomputed, structural validation still never crashes
    for (int t = 0; t < trials; ++t) {
        auto bad = good;
        bad[PN_HEADER_SIZE + rng() % (bad.size() - PN_HEADER_SIZE)] ^= (uint8_t)(1u << (rng() % 8));
        reseal(bad);
        (void)load(bad, bad.size());
    }
}

TEST_CASE("structural errors behind a valid checksum get their own codes") {
    const auto good = small_asset();
    CHECK(load(with_section(good, PN_SECTION_INFO, [](auto& s) { poke<uint32_t>(s, 4, 101); }), 0) != PN_OK);
    auto r = with_section(good, PN_SECTION_INFO, [](auto& s) { poke<uint32_t>(s, 4, 101); });  // affected > vertices
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_INFO, [](auto& s) { s.push_back(0); });
    CHECK(load(r, r.size()) == PN_ERROR_SIZE_MISMATCH);
    r = with_section(good, PN_SECTION_INFO, [](auto& s) { poke<uint32_t>(s, 16, 0); });  // zero bases
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_INFO, [](auto& s) { poke<float>(s, 32, NAN); });
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_RUNS, [](auto& s) { poke<uint32_t>(s, 0, 99); });  // run out of mesh
    CHECK(load(r, r.size()) == PN_ERROR_INDEX_OUT_OF_RANGE);
    r = with_section(good, PN_SECTION_RUNS, [](auto& s) { poke<uint32_t>(s, 4, 0); });  // empty run
    CHECK(load(r, r.size()) == PN_ERROR_INDEX_OUT_OF_RANGE);
    r = with_section(good, PN_SECTION_BASES, [](auto& s) { s.resize(s.size() - 2); });
    CHECK(load(r, r.size()) == PN_ERROR_SIZE_MISMATCH);
    r = with_section(good, PN_SECTION_WEIGHTS, [](auto& s) { poke<uint32_t>(s, 0, 7); });  // table kind
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_WEIGHTS, [](auto& s) { poke<float>(s, 16, 5.f); });  // s_min > s_max
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_WEIGHTS, [](auto& s) { poke<float>(s, 40, INFINITY); });
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_POSE, [](auto& s) { s[16 + 8] ^= 1; });  // name no longer matches hash
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
    r = with_section(good, PN_SECTION_BASIS_INFO, [](auto& s) { poke<float>(s, 0, -1.f); });
    CHECK(load(r, r.size()) == PN_ERROR_BAD_VALUE);
}
