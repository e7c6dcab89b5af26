// The .pnc format: a committed golden v1 clip keeps decoding to the recorded samples, and
// hostile bytes (truncation, bit flips, wrong fields behind a valid checksum) are rejected
// with the right code, never a crash (this suite also runs under ASan + UBSan).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "clip_support.hpp"
#include "pneuma/baker/container_writer.hpp"

using namespace pneuma_test;

namespace {

const std::string kGolden = std::string(PNEUMA_TEST_DATA) + "/golden_clip_v1.pnc";
const std::string kExpected = std::string(PNEUMA_TEST_DATA) + "/golden_clip_v1_expected.txt";

// A small clip with both curves and all event kinds.
pneuma::baker::RawClip golden_raw() {
    pneuma::baker::RawClip raw;
    std::vector<double> v, s;
    for (int k = 0; k <= 800; ++k) {  // 8 s at 100 Hz
        const double t = k / 100.0;
        v.push_back(0.25 - 0.25 * std::cos(2 * M_PI * t / 4.0) + 0.05 * std::sin(2 * M_PI * t / 1.3));
        s.push_back(0.6 + 0.2 * std::sin(2 * M_PI * t / 8.0));
    }
    REQUIRE(pneuma::baker::fit_curve(v, 100.0, 0.005, raw.volume));
    REQUIRE(pneuma::baker::fit_curve(s, 100.0, 0.005, raw.share));
    raw.has_share = true;
    raw.info.duration_s = 8.f;
    raw.info.flags = PN_CLIP_FLAG_LOOPABLE;
    raw.info.v_zero = PN_CLIP_ZERO_END_EXPIRATORY;
    raw.info.rest_level_l = 0.25f;
    raw.info.source_rate_hz = 100.f;
    raw.info.breath_rate_bpm = 15.f;
    raw.info.tidal_volume_l = 0.5f;
    raw.info.tolerance_l = 0.005f;
    raw.info.max_error_l = (float)raw.volume.max_error;
    raw.info.share_tolerance = 0.005f;
    raw.info.share_max_error = (float)raw.share.max_error;
    raw.info.default_share = 0.6f;
    raw.events = {{0.f, PN_EVENT_INHALE}, {2.f, PN_EVENT_EXHALE}, {4.f, PN_EVENT_INHALE}, {4.f, PN_EVENT_SIGH}, {6.f, PN_EVENT_EXHALE}};
    raw.metadata_json = "{\"generator\":\"golden\"}";
    return raw;
}

std::vector<uint8_t> good_bytes() {
    std::vector<uint8_t> out;
    REQUIRE(pneuma::baker::write_clip(golden_raw(), out));
    return out;
}

pn_result load(const std::vector<uint8_t>& bytes, size_t size) {
    pneuma::baker::AlignedBytes b(bytes.data(), size);
    pn_clip c;
    const pn_result r = pn_clip_load(b.data(), size, &c);
    if (r != PN_OK) CHECK(c.info == nullptr);  // zeroed on failure
    return r;
}

// Rebuilds the clip with one section edited (or removed, or added) behind a valid checksum.
template <class Edit>
std::vector<uint8_t> with_section(const std::vector<uint8_t>& good, uint32_t kind, Edit edit, uint32_t version = 1,
                                  uint32_t section_version = 1) {
    pneuma::baker::AlignedBytes b(good.data(), good.size());
    pn_container c;
    REQUIRE(pn_container_open(b.data(), b.size(), PN_MAGIC_CLIP, 1, &c) == PN_OK);
    pneuma::baker::ContainerWriter w;
    for (uint32_t i = 0; i < c.header.section_count; ++i) {
        const pn_section_entry& e = c.sections[i];
        std::vector<uint8_t> s(b.data() + e.offset, b.data() + e.offset + e.size);
        uint32_t sv = 1;
        if (e.kind == kind) {
            if (!edit(s)) continue;  // edit returns false: drop the section
            sv = section_version;
        }
        w.add(e.kind, s, sv);
    }
    return w.finish(PN_MAGIC_CLIP, version);
}

template <class T>
void poke(std::vector<uint8_t>& s, size_t offset, T value) {
    std::memcpy(s.data() + offset, &value, sizeof(T));
}

}  // namespace

TEST_CASE("golden v1 .pnc decodes to the recorded samples") {
    if (std::getenv("PNEUMA_WRITE_GOLDEN")) {
        const auto bytes = good_bytes();
        REQUIRE(pneuma::baker::write_file_atomic(kGolden, std::span<const uint8_t>(bytes)));
        pneuma::baker::AlignedBytes b(bytes.data(), bytes.size());
        pn_clip c;
        REQUIRE(pn_clip_load(b.data(), b.size(), &c) == PN_OK);
        std::ostringstream txt;
        txt.precision(9);
        for (int k = 0; k <= 80; ++k) {
            float v, s;
            pn_clip_sample(&c, k * 0.1f, 0, nullptr, &v, &s);
            txt << k * 0.1f << ' ' << v << ' ' << s << '\n';
        }
        REQUIRE(pneuma::baker::write_file_atomic(kExpected, txt.str()));
    }
    pneuma::baker::AlignedBytes bytes;
    REQUIRE(pneuma::baker::read_file(kGolden, bytes));
    pn_clip c;
    REQUIRE(pn_clip_load(bytes.data(), bytes.size(), &c) == PN_OK);
    CHECK(c.container.header.version == 1);
    CHECK(pn_clip_duration(&c) == 8.f);
    CHECK(pn_clip_event_count(&c) == 5);
    CHECK(c.share != nullptr);
    CHECK(pn_clip_events(&c)[3].kind == PN_EVENT_SIGH);
    uint64_t meta_size = 0;
    const char* meta = pn_clip_metadata(&c, &meta_size);
    CHECK(std::string(meta, meta_size) == "{\"generator\":\"golden\"}");
    std::ifstream in(kExpected);
    REQUIRE(in.good());
    double worst = 0;
    int rows = 0;
    float t, ev, es;
    pn_clip_cursor cur;
    pn_clip_cursor_reset(&cur);
    while (in >> t >> ev >> es) {
        float v, s;
        pn_clip_sample(&c, t, 0, &cur, &v, &s);
        worst = std::max({worst, (double)std::fabs(v - ev), (double)std::fabs(s - es)});
        ++rows;
    }
    CHECK(rows == 81);
    CHECK(worst <= 1e-6);
}

TEST_CASE("clip truncation at every length is rejected") {
    const auto good = good_bytes();
    CHECK(load(good, good.size()) == PN_OK);
    for (size_t n = 0; n < good.size(); ++n) {
        const pn_result r = load(good, n);
        CHECK(r != PN_OK);
        if (n >= PN_HEADER_SIZE) CHECK(r == PN_ERROR_TRUNCATED);
    }
}

TEST_CASE("clip header errors have distinct codes") {
    const auto good = good_bytes();
    auto bad = good;
    bad[0] = 'X';
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_MAGIC);
    // a baked asset is not a clip
    bad = good;
    poke<uint32_t>(bad, 0, PN_MAGIC_BAKED);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_MAGIC);
    bad = good;
    poke<uint32_t>(bad, 4, PN_CLIP_VERSION + 1);
    CHECK(load(bad, bad.size()) == PN_ERROR_UNSUPPORTED_VERSION);
    bad = good;
    poke<uint32_t>(bad, 24, 0xDEADBEEF);
    CHECK(load(bad, bad.size()) == PN_ERROR_CHECKSUM);
    bad = good;
    poke<uint32_t>(bad, 28, 1);
    CHECK(load(bad, bad.size()) == PN_ERROR_BAD_HEADER);
    // misaligned bytes
    std::vector<uint8_t> raw(good.size() + 16);
    pneuma::baker::AlignedBytes b(raw.data(), raw.size());
    std::memcpy(b.data() + 4, good.data(), good.size());
    pn_clip c;
    CHECK(pn_clip_load(b.data() + 4, good.size(), &c) == PN_ERROR_MISALIGNED);
    CHECK(pn_clip_load(nullptr, 10, &c) == PN_ERROR_NULL_ARGUMENT);
    CHECK(pn_clip_load(good.data(), good.size(), nullptr) == PN_ERROR_NULL_ARGUMENT);
}

TEST_CASE("clip section errors behind a valid checksum") {
    const auto good = good_bytes();
    auto keep = [](std::vector<uint8_t>&) { return true; };
    auto drop = [](std::vector<uint8_t>&) { return false; };
    // required sections
    CHECK(load(with_section(good, PN_SECTION_CLIP_INFO, drop), 0) != PN_OK);
    auto b = with_section(good, PN_SECTION_CLIP_INFO, drop);
    CHECK(load(b, b.size()) == PN_ERROR_MISSING_SECTION);
    b = with_section(good, PN_SECTION_CLIP_VOLUME, drop);
    CHECK(load(b, b.size()) == PN_ERROR_MISSING_SECTION);
    b = with_section(good, PN_SECTION_CLIP_SHARE, drop);  // flag says there is one
    CHECK(load(b, b.size()) == PN_ERROR_MISSING_SECTION);
    b = with_section(good, PN_SECTION_CLIP_EVENTS, drop);
    CHECK(load(b, b.size()) == PN_ERROR_MISSING_SECTION);
    b = with_section(good, PN_SECTION_META, drop);  // optional
    CHECK(load(b, b.size()) == PN_OK);
    // future section layouts
    b = with_section(good, PN_SECTION_CLIP_INFO, keep, 1, 2);
    CHECK(load(b, b.size()) == PN_ERROR_UNSUPPORTED_VERSION);
    b = with_section(good, PN_SECTION_CLIP_VOLUME, keep, 1, 2);
    CHECK(load(b, b.size()) == PN_ERROR_UNSUPPORTED_VERSION);
    b = with_section(good, PN_SECTION_CLIP_EVENTS, keep, 1, 2);
    CHECK(load(b, b.size()) == PN_ERROR_UNSUPPORTED_VERSION);

    struct Case {
        const char* what;
        uint32_t kind;
        size_t offset;
        int type;  // 0 float, 1 u32
        double value;
        pn_result expect;
    };
    const Case cases[] = {
        {"duration NaN", PN_SECTION_CLIP_INFO, 0, 0, NAN, PN_ERROR_BAD_VALUE},
        {"duration 0", PN_SECTION_CLIP_INFO, 0, 0, 0.0, PN_ERROR_BAD_VALUE},
        {"duration beyond a day", PN_SECTION_CLIP_INFO, 0, 0, 1e6, PN_ERROR_BAD_VALUE},
        {"duration longer than the curves", PN_SECTION_CLIP_INFO, 0, 0, 9.0, PN_ERROR_SIZE_MISMATCH},
        {"unknown flag", PN_SECTION_CLIP_INFO, 4, 1, 64, PN_ERROR_BAD_VALUE},
        {"share flag cleared, section present", PN_SECTION_CLIP_INFO, 4, 1, PN_CLIP_FLAG_LOOPABLE, PN_ERROR_BAD_SECTION},
        {"event count larger than the section", PN_SECTION_CLIP_INFO, 8, 1, 6, PN_ERROR_SIZE_MISMATCH},
        {"event count absurd", PN_SECTION_CLIP_INFO, 8, 1, 0xFFFFFFF0u, PN_ERROR_BAD_VALUE},
        {"v_zero unknown", PN_SECTION_CLIP_INFO, 12, 1, 7, PN_ERROR_BAD_VALUE},
        {"rest level infinite", PN_SECTION_CLIP_INFO, 16, 0, INFINITY, PN_ERROR_BAD_VALUE},
        {"negative rate", PN_SECTION_CLIP_INFO, 20, 0, -1.0, PN_ERROR_BAD_VALUE},
        {"default share above 1", PN_SECTION_CLIP_INFO, 48, 0, 1.5, PN_ERROR_BAD_VALUE},
        {"reserved", PN_SECTION_CLIP_INFO, 52, 1, 1, PN_ERROR_BAD_VALUE},
        {"curve encoding", PN_SECTION_CLIP_VOLUME, 0, 1, 9, PN_ERROR_BAD_VALUE},
        {"control count above the data", PN_SECTION_CLIP_VOLUME, 4, 1, 100000, PN_ERROR_SIZE_MISMATCH},
        {"control count below 4", PN_SECTION_CLIP_VOLUME, 4, 1, 3, PN_ERROR_BAD_VALUE},
        {"knot spacing 0", PN_SECTION_CLIP_VOLUME, 8, 0, 0.0, PN_ERROR_BAD_VALUE},
        {"knot spacing NaN", PN_SECTION_CLIP_VOLUME, 8, 0, NAN, PN_ERROR_BAD_VALUE},
        {"knots too short for the duration", PN_SECTION_CLIP_VOLUME, 8, 0, 0.001, PN_ERROR_SIZE_MISMATCH},
        {"knots far past the duration", PN_SECTION_CLIP_VOLUME, 8, 0, 10.0, PN_ERROR_SIZE_MISMATCH},
        {"offset NaN", PN_SECTION_CLIP_VOLUME, 12, 0, NAN, PN_ERROR_BAD_VALUE},
        {"negative scale", PN_SECTION_CLIP_VOLUME, 16, 0, -1.0, PN_ERROR_BAD_VALUE},
        {"huge scale", PN_SECTION_CLIP_VOLUME, 16, 0, 1e9, PN_ERROR_BAD_VALUE},
        {"min above max", PN_SECTION_CLIP_VOLUME, 20, 0, 1e6, PN_ERROR_BAD_VALUE},
        {"curve reserved", PN_SECTION_CLIP_VOLUME, 28, 1, 1, PN_ERROR_BAD_VALUE},
        {"share encoding", PN_SECTION_CLIP_SHARE, 0, 1, 1, PN_ERROR_BAD_VALUE},
        {"event time NaN", PN_SECTION_CLIP_EVENTS, 0, 0, NAN, PN_ERROR_BAD_VALUE},
        {"event time negative", PN_SECTION_CLIP_EVENTS, 0, 0, -1.0, PN_ERROR_BAD_VALUE},
        {"events unsorted", PN_SECTION_CLIP_EVENTS, 8, 0, 5.0, PN_ERROR_BAD_VALUE},
        {"event at the duration", PN_SECTION_CLIP_EVENTS, 32, 0, 8.0, PN_ERROR_BAD_VALUE},
        {"event kind unknown", PN_SECTION_CLIP_EVENTS, 4, 1, PN_EVENT_KIND_COUNT, PN_ERROR_BAD_VALUE},
    };
    for (const Case& k : cases) {
        CAPTURE(k.what);
        b = with_section(good, k.kind, [&](std::vector<uint8_t>& s) {
            if (k.type == 0) poke<float>(s, k.offset, (float)k.value);
            else poke<uint32_t>(s, k.offset, (uint32_t)k.value);
            return true;
        });
        CHECK(load(b, b.size()) == k.expect);
    }
    // section sizes that disagree with their counts
    b = with_section(good, PN_SECTION_CLIP_INFO, [](std::vector<uint8_t>& s) { s.resize(60); return true; });
    CHECK(load(b, b.size()) == PN_ERROR_SIZE_MISMATCH);
    b = with_section(good, PN_SECTION_CLIP_VOLUME, [](std::vector<uint8_t>& s) { s.resize(s.size() - 2); return true; });
    CHECK(load(b, b.size()) == PN_ERROR_SIZE_MISMATCH);
    b = with_section(good, PN_SECTION_CLIP_VOLUME, [](std::vector<uint8_t>& s) { s.resize(16); return true; });
    CHECK(load(b, b.size()) == PN_ERROR_SIZE_MISMATCH);
    b = with_section(good, PN_SECTION_CLIP_EVENTS, [](std::vector<uint8_t>& s) { s.resize(s.size() + 8); return true; });
    CHECK(load(b, b.size()) == PN_ERROR_SIZE_MISMATCH);
}

TEST_CASE("random bit flips never crash and are caught by the checksum") {
    const auto good = good_bytes();
    std::mt19937 rng(11);
    for (int i = 0; i < 2000; ++i) {
        auto bad = good;
        const size_t at = rng() % bad.size();
        bad[at] ^= (uint8_t)(1u << (rng() % 8));
        const pn_result r = load(bad, bad.size());
        CHECK(r != PN_OK);
    }
}

TEST_CASE("the writer refuses inconsistent clips, naming the field") {
    auto raw = golden_raw();
    std::vector<uint8_t> out;
    raw.events.push_back({1.f, PN_EVENT_INHALE});  // after 6 s: unsorted
    auto s = pneuma::baker::write_clip(raw, out);
    CHECK(!s);
    CHECK(s.message().find("events[5]") != std::string::npos);
    raw = golden_raw();
    raw.info.duration_s = 20.f;
    s = pneuma::baker::write_clip(raw, out);
    CHECK(!s);
    CHECK(s.message().find("volume curve") != std::string::npos);
    raw = golden_raw();
    raw.volume.q.pop_back();
    CHECK(!pneuma::baker::write_clip(raw, out));
}
