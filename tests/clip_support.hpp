// Shared helpers for the clip tests: clips built in memory and kept in aligned storage.
#pragma once

#include <cmath>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "ci.hpp"
#include "pneuma/baker/clip.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/clip.h"

namespace pneuma_test {

// A loaded clip with its bytes and the raw form it was written from.
struct ClipAsset {
    pneuma::baker::RawClip raw;
    std::vector<uint8_t> file;
    pneuma::baker::AlignedBytes bytes;
    pn_clip clip{};
};

inline bool load_clip(ClipAsset& a) {
    if (!pneuma::baker::write_clip(a.raw, a.file)) return false;
    a.bytes = pneuma::baker::AlignedBytes(a.file.data(), a.file.size());
    return pn_clip_load(a.bytes.data(), a.bytes.size(), &a.clip) == PN_OK;
}

// A procedural clip from the runtime generator (deterministic for a seed).
inline bool procedural_clip(ClipAsset& a, pn_breath_state state, float seconds, uint32_t seed = 3, double tol = 0.01) {
    pneuma::baker::BreathBakeOptions o;
    pn_breath_params_preset(state, &o.params);
    o.seconds = seconds;
    o.seed = seed;
    o.fit.tolerance_l = tol;
    if (!pneuma::baker::bake_breath(o, a.raw)) return false;
    return load_clip(a);
}

// Path of the shared data folder when it exists, else empty (tests skip otherwise: ci.hpp).
inline std::string shared_data(const std::string& rel) {
    const std::string p = std::string(PNEUMA_SHARED_DATA) + "/" + rel;
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0 ? p : std::string();
}

// The same, for a test that needs the file: empty after reporting the skip (ci.hpp: under
// CI=true a skip is a failure).
inline std::string require_shared_data(const std::string& rel) {
    const std::string p = shared_data(rel);
    if (p.empty()) skip("../shared/data/" + rel + " is absent");
    return p;
}

}  // namespace pneuma_test
