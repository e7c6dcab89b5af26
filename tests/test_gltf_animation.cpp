// The glTF output keeps the character's own animations (issue 15, item 3): every translation,
// rotation and scale channel of the source comes out with the same target, interpolation and
// sampler input/output bytes, and the breathing weights animation is added beside them or merged
// into each (looped over the animation's duration). Checked on a generated skinned character
// whose animations use LINEAR, STEP and CUBICSPLINE, float and normalised-short outputs and a
// sparse accessor (always runs), and on CesiumMan's walk from ../shared/data (skipped when absent,
// a failure under CI=true); and channels that are not valid glTF 2.0 are left out on import,
// each named. Every output goes through the Khronos glTF Validator (gltf_validator.hpp), and the
// outputs of both modes are played in three.js (scripts/check-gltf-animation.sh: the skeleton
// moves and the morph weights change at once). The source GLBs are assembled here with
// nlohmann-json, not by the code under test, and every check reads the output's bytes directly.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneuma/baker/bake.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/preview.hpp"
#include "ci.hpp"
#include "gltf_validator.hpp"
#include "skinned_character.hpp"
#include "tool_support.hpp"

using namespace pneuma::baker;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Where the tests write their outputs, and the sources they make (some of them invalid glTF).
fs::path out_dir() {
    const fs::path dir = fs::temp_directory_path() / "pneuma_gltf_animation_test";
    fs::create_directories(dir);
    return dir;
}
fs::path source_dir() {
    const fs::path dir = fs::temp_directory_path() / "pneuma_gltf_animation_sources";
    fs::create_directories(dir);
    return dir;
}

// CHECKs that three.js plays each file's walk and breathing together (files named *_separate.glb
// or *_merge.glb); a skip where node or npm is missing or offline (a failure under CI=true).
void check_plays_in_threejs(const std::vector<std::string>& files) {
    std::string cmd = std::string("bash '") + PNEUMA_CHECK_GLTF_ANIMATION + "' --npm-dir '" + PNEUMA_NPM_THREE_DIR + "'";
    for (const std::string& f : files) cmd += " '" + f + "'";
    const pneuma_test::ToolRun r = pneuma_test::run_shell(cmd + " 2>&1");
    if (r.code == 77) return pneuma_test::skip("three.js check: " + r.out);
    INFO(r.out);
    CHECK_MESSAGE(r.code == 0, "three.js did not play the walk and the breathing together (its output above)");
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// ---- GLB in and out (JSON chunk + BIN chunk) --------------------------------------------------

struct Glb {
    json doc;
    std::vector<uint8_t> bin;
};

uint32_t u32_at(const std::vector<uint8_t>& b, size_t o) {
    uint32_t v;
    std::memcpy(&v, &b[o], 4);
    return v;
}

Glb parse(const std::vector<uint8_t>& b) {
    REQUIRE(b.size() >= 20);
    REQUIRE(u32_at(b, 0) == 0x46546C67u);
    REQUIRE(u32_at(b, 8) == b.size());
    const uint32_t jl = u32_at(b, 12);
    Glb g;
    g.doc = json::parse(b.begin() + 20, b.begin() + 20 + jl);
    const size_t bo = 20 + jl;
    if (bo + 8 <= b.size()) g.bin.assign(b.begin() + bo + 8, b.begin() + bo + 8 + u32_at(b, bo));
    return g;
}

std::vector<uint8_t> serialise(const Glb& g) {
    std::string js = g.doc.dump();
    while (js.size() % 4) js += ' ';
    std::vector<uint8_t> bin = g.bin;
    while (bin.size() % 4) bin.push_back(0);
    std::vector<uint8_t> out;
    auto put = [&](uint32_t v) { out.insert(out.end(), (uint8_t*)&v, (uint8_t*)&v + 4); };
    put(0x46546C67u), put(2), put(uint32_t(12 + 8 + js.size() + 8 + bin.size()));
    put((uint32_t)js.size()), put(0x4E4F534Au);
    out.insert(out.end(), js.begin(), js.end());
    put((uint32_t)bin.size()), put(0x004E4942u);
    out.insert(out.end(), bin.begin(), bin.end());
    return out;
}

// Appends raw bytes as a bufferView; returns its index.
int add_view(Glb& g, const void* data, size_t n) {
    while (g.bin.size() % 4) g.bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", g.bin.size()}, {"byteLength", n}};
    g.bin.insert(g.bin.end(), (const uint8_t*)data, (const uint8_t*)data + n);
    g.doc["bufferViews"].push_back(v);
    g.doc["buffers"][0]["byteLength"] = g.bin.size();
    return (int)g.doc["bufferViews"].size() - 1;
}

template <class T>
int add_accessor(Glb& g, const std::vector<T>& v, int component_type, const char* type, size_t comps, bool normalized = false) {
    json a = {{"bufferView", add_view(g, v.data(), v.size() * sizeof(T))}, {"componentType", component_type},
              {"count", v.size() / comps}, {"type", type}};
    if (normalized) a["normalized"] = true;
    if (std::string(type) == "SCALAR" && component_type == 5126 && !v.empty())
        a["min"] = {*std::min_element(v.begin(), v.end())}, a["max"] = {*std::max_element(v.begin(), v.end())};
    g.doc["accessors"].push_back(a);
    return (int)g.doc["accessors"].size() - 1;
}

size_t comps_of(const std::string& t) {
    return t == "SCALAR" ? 1 : t == "VEC2" ? 2 : t == "VEC3" ? 3 : t == "VEC4" ? 4 : t == "MAT4" ? 16 : 0;
}
size_t component_bytes(int ct) { return ct == 5120 || ct == 5121 ? 1 : ct == 5122 || ct == 5123 ? 2 : 4; }

// An accessor's description and its elements' bytes, packed (stride and sparse resolved).
struct Elements {
    int component_type = 0;
    std::string type;
    size_t count = 0;
    bool normalized = false;
    std::vector<uint8_t> bytes;
    bool operator==(const Elements&) const = default;
};

Elements elements(const Glb& g, int index) {
    const json& a = g.doc["accessors"].at(index);
    Elements e;
    e.component_type = a["componentType"], e.type = a["type"], e.count = a["count"], e.normalized = a.value("normalized", false);
    const size_t elem = comps_of(e.type) * component_bytes(e.component_type);
    e.bytes.assign(e.count * elem, 0);
    auto view = [&](int bv, size_t& stride) {
        const json& v = g.doc["bufferViews"].at(bv);
        stride = v.value("byteStride", (size_t)0);
        return g.bin.data() + v.value("byteOffset", (size_t)0);
    };
    if (a.contains("bufferView")) {
        size_t stride;
        const uint8_t* p = view(a["bufferView"], stride) + a.value("byteOffset", (size_t)0);
        if (stride == 0) stride = elem;
        for (size_t i = 0; i < e.count; ++i) std::memcpy(&e.bytes[i * elem], p + i * stride, elem);
    }
    if (a.contains("sparse")) {
        const json& s = a["sparse"];
        size_t unused;
        const uint8_t* ip = view(s["indices"]["bufferView"], unused) + s["indices"].value("byteOffset", (size_t)0);
        const uint8_t* vp = view(s["values"]["bufferView"], unused) + s["values"].value("byteOffset", (size_t)0);
        const int ict = s["indices"]["componentType"];
        for (size_t k = 0; k < s["count"].get<size_t>(); ++k) {
            uint32_t i = 0;
            std::memcpy(&i, ip + k * component_bytes(ict), component_bytes(ict));
            std::memcpy(&e.bytes[i * elem], vp + k * elem, elem);
        }
    }
    return e;
}

std::vector<float> floats(const Glb& g, int index) {
    const Elements e = elements(g, index);
    std::vector<float> f(e.bytes.size() / 4);
    std::memcpy(f.data(), e.bytes.data(), f.size() * 4);
    return f;
}

int find_animation(const Glb& g, const std::string& name) {
    const json& as = g.doc["animations"];
    for (size_t i = 0; i < as.size(); ++i)
        if (as[i].value("name", std::string()) == name) return (int)i;
    return -1;
}

// ---- the generated character and its animations -----------------------------------------------

std::vector<float> quat_x(double angle) { return {(float)std::sin(angle / 2), 0.f, 0.f, (float)std::cos(angle / 2)}; }

// The skinned synthetic body (tests/skinned_character.hpp) with three animations added:
// "Walk" (2 s): LINEAR float rotations of both thighs, a CUBICSPLINE hip translation, a STEP head
//   scale whose output is a sparse accessor, a LINEAR normalised-short rotation of the spine and
//   a weights channel on the body (which gets a morph target of its own for it);
// "Idle" (keys from 0.2 s to 3.3 s): a LINEAR rotation of the neck;
// "Face": only a weights channel (dropped in the output, so it is last: the others keep their
//   indices).
std::vector<uint8_t> animated_character(const BreathingModelView& body) {
    Glb g = parse(pneuma_test::skinned_glb(body, "mixamorig:", nullptr));
    const int hips = 0, spine = 1, neck = 4, head = 5, left_thigh = 14, right_thigh = 17, mesh_node = 20;
    REQUIRE(g.doc["nodes"][mesh_node].contains("mesh"));
    // The body's own morph target (the importer does not carry it over; its weights channel is
    // what the writer has to drop).
    const size_t V = g.doc["accessors"][g.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()]["count"];
    std::vector<float> zeros(V * 3, 0.f);
    const int target = add_accessor(g, zeros, 5126, "VEC3", 3);
    g.doc["accessors"][target]["min"] = {0, 0, 0}, g.doc["accessors"][target]["max"] = {0, 0, 0};
    g.doc["meshes"][0]["primitives"][0]["targets"] = json::array({{{"POSITION", target}}});
    g.doc["meshes"][0]["weights"] = {0.0};

    json walk = {{"name", "Walk"}, {"samplers", json::array()}, {"channels", json::array()}};
    auto channel = [&](json& an, int input, int output, const char* interp, int node, const char* path) {
        an["samplers"].push_back({{"input", input}, {"output", output}, {"interpolation", interp}});
        an["channels"].push_back({{"sampler", an["samplers"].size() - 1}, {"target", {{"node", node}, {"path", path}}}});
    };
    const std::vector<float> t5 = {0.f, 0.5f, 1.f, 1.5f, 2.f};
    const int in5 = add_accessor(g, t5, 5126, "SCALAR", 1);
    std::vector<float> lq, rq;
    for (float t : t5) {
        const auto a = quat_x(0.4 * std::sin(3.14159 * t)), b = quat_x(-0.4 * std::sin(3.14159 * t));
        lq.insert(lq.end(), a.begin(), a.end()), rq.insert(rq.end(), b.begin(), b.end());
    }
    channel(walk, in5, add_accessor(g, lq, 5126, "VEC4", 4), "LINEAR", left_thigh, "rotation");
    channel(walk, in5, add_accessor(g, rq, 5126, "VEC4", 4), "LINEAR", right_thigh, "rotation");
    std::vector<float> cubic;  // per key: in-tangent, value, out-tangent
    for (float t : t5) {
        const float y = 1.0f + 0.03f * std::cos(6.28318f * t), dy = -0.03f * 6.28318f * std::sin(6.28318f * t);
        for (float v : {0.f, dy, 0.f, 0.f, y, 0.f, 0.f, dy, 0.f}) cubic.push_back(v);
    }
    channel(walk, in5, add_accessor(g, cubic, 5126, "VEC3", 3), "CUBICSPLINE", hips, "translation");
    // STEP scale: a base view of ones, one key replaced through a sparse accessor.
    const std::vector<float> t3 = {0.f, 0.9f, 1.7f};
    std::vector<float> ones(9, 1.f);
    const int scale = add_accessor(g, ones, 5126, "VEC3", 3);
    const std::vector<uint8_t> sparse_index = {1};
    const std::vector<float> sparse_value = {1.1f, 1.05f, 1.1f};
    g.doc["accessors"][scale]["sparse"] = {{"count", 1},
                                           {"indices", {{"bufferView", add_view(g, sparse_index.data(), 1)}, {"componentType", 5121}}},
                                           {"values", {{"bufferView", add_view(g, sparse_value.data(), 12)}}}};
    channel(walk, add_accessor(g, t3, 5126, "SCALAR", 1), scale, "STEP", head, "scale");
    std::vector<int16_t> sq;
    for (float t : t5) {
        const auto q = quat_x(0.1 * std::sin(6.28318 * t));
        for (float c : q) sq.push_back((int16_t)std::lround(c * 32767.0));
    }
    channel(walk, in5, add_accessor(g, sq, 5122, "VEC4", 4, true), "LINEAR", spine, "rotation");
    const std::vector<float> w5 = {0.f, 1.f, 0.f, 1.f, 0.f};
    channel(walk, in5, add_accessor(g, w5, 5126, "SCALAR", 1), "LINEAR", mesh_node, "weights");

    json idle = {{"name", "Idle"}, {"samplers", json::array()}, {"channels", json::array()}};
    const std::vector<float> ti = {0.2f, 1.4f, 3.3f};
    std::vector<float> nq;
    for (double a : {0.0, 0.15, 0.0}) {
        const auto q = quat_x(a);
        nq.insert(nq.end(), q.begin(), q.end());
    }
    channel(idle, add_accessor(g, ti, 5126, "SCALAR", 1), add_accessor(g, nq, 5126, "VEC4", 4), "LINEAR", neck, "rotation");

    json face = {{"name", "Face"}, {"samplers", json::array()}, {"channels", json::array()}};
    channel(face, in5, add_accessor(g, w5, 5126, "SCALAR", 1), "LINEAR", mesh_node, "weights");
    g.doc["animations"] = json::array({walk, idle, face});
    return serialise(g);
}

// A breathing clip that is periodic (its last sample equals its first), 0.8 s long, so a
// looped value is the same whichever side of a period boundary it is read from.
std::vector<BreathSample> periodic_clip() {
    std::vector<BreathSample> c;
    for (int i = 0; i <= 16; ++i) {
        const float t = 0.05f * i, ph = 6.2831853f * t / 0.8f;
        c.push_back({t, 0.5f + 0.3f * std::sin(ph), 1.2f - 1.2f * std::cos(ph)});
    }
    c.back().s = c.front().s, c.back().v = c.front().v;
    return c;
}

// ---- checks ------------------------------------------------------------------------------------

// Every translation, rotation and scale channel of source animation `sa` has a channel with the
// same target node and path in output animation `oa`, whose sampler has the same interpolation
// and the same input and output elements, byte for byte; the output has no other channels but
// breathing weights channels. Returns the number of channels compared.
size_t check_channels_identical(const Glb& src, int sa, const Glb& out, int oa) {
    const json& s = src.doc["animations"][sa];
    const json& o = out.doc["animations"][oa];
    std::map<std::pair<int, std::string>, const json*> by_target;
    for (const json& ch : o["channels"]) by_target[{ch["target"]["node"].get<int>(), ch["target"]["path"].get<std::string>()}] = &ch;
    size_t compared = 0;
    for (const json& ch : s["channels"]) {
        const std::string path = ch["target"]["path"];
        if (path == "weights") continue;
        const int node = ch["target"]["node"];
        INFO("animation " << sa << " channel on node " << node << " " << path);
        auto it = by_target.find({node, path});
        REQUIRE(it != by_target.end());
        const json& ss = s["samplers"][ch["sampler"].get<int>()];
        const json& os = o["samplers"][(*it->second)["sampler"].get<int>()];
        CHECK(ss.value("interpolation", std::string("LINEAR")) == os.value("interpolation", std::string("LINEAR")));
        CHECK(elements(src, ss["input"]) == elements(out, os["input"]));
        CHECK(elements(src, ss["output"]) == elements(out, os["output"]));
        ++compared;
    }
    size_t others = 0;
    for (const json& ch : o["channels"])
        if (ch["target"]["path"] != "weights") ++others;
    CHECK(others == compared);
    return compared;
}

// The nodes whose mesh has `targets` morph targets (the breathing ones).
std::vector<int> target_nodes(const Glb& g, size_t targets) {
    std::vector<int> n;
    for (size_t i = 0; i < g.doc["nodes"].size(); ++i) {
        const json& node = g.doc["nodes"][i];
        if (node.contains("mesh") && g.doc["meshes"][node["mesh"].get<int>()]["primitives"][0]["targets"].size() == targets)
            n.push_back((int)i);
    }
    return n;
}

// The breathing animation's weights at time t: linear between its keys, clamped at the ends.
std::vector<double> sample(const std::vector<float>& times, const std::vector<float>& w, size_t T, double t) {
    std::vector<double> r(T);
    size_t j = std::upper_bound(times.begin(), times.end(), (float)t) - times.begin();
    j = std::clamp<size_t>(j, 1, times.size() - 1);
    const double u = std::clamp((t - times[j - 1]) / (times[j] - times[j - 1]), 0.0, 1.0);
    for (size_t m = 0; m < T; ++m) r[m] = (1 - u) * w[(j - 1) * T + m] + u * w[j * T + m];
    return r;
}

// Merge mode: output animation `oa` has one weights channel per breathing node, all on one LINEAR
// sampler whose times run from 0 to `duration` (strictly increasing) and whose weights are the
// separate breathing animation's (times bt, weights bw, period bt.back() - bt.front()) looped.
void check_merged(const Glb& out, int oa, double duration, const std::vector<float>& bt, const std::vector<float>& bw, size_t T) {
    const json& o = out.doc["animations"][oa];
    const std::vector<int> nodes = target_nodes(out, T);
    REQUIRE(!nodes.empty());
    std::vector<int> weight_nodes;
    int sampler = -1;
    for (const json& ch : o["channels"])
        if (ch["target"]["path"] == "weights") {
            weight_nodes.push_back(ch["target"]["node"]);
            if (sampler >= 0) CHECK(ch["sampler"].get<int>() == sampler);
            sampler = ch["sampler"];
        }
    std::sort(weight_nodes.begin(), weight_nodes.end());
    CHECK(weight_nodes == nodes);
    REQUIRE(sampler >= 0);
    const json& s = o["samplers"][sampler];
    CHECK(s.value("interpolation", std::string("LINEAR")) == "LINEAR");
    const std::vector<float> t = floats(out, s["input"]), w = floats(out, s["output"]);
    REQUIRE(t.size() >= 2);
    REQUIRE(w.size() == t.size() * T);
    CHECK(t.front() == 0.f);
    CHECK(t.back() == (float)duration);
    for (size_t i = 1; i < t.size(); ++i) REQUIRE(t[i] > t[i - 1]);
    // Compared at 1,000 instants over the duration (between keys too, as an engine samples it).
    const double period = (double)bt.back() - bt.front();
    double err = 0, range = 0;
    for (int i = 0; i <= 1000; ++i) {
        const double at = duration * i / 1000.0;
        const std::vector<double> got = sample(t, w, T, at), ref = sample(bt, bw, T, bt.front() + std::fmod(at, period));
        for (size_t m = 0; m < T; ++m) err = std::max(err, std::fabs(got[m] - ref[m])), range = std::max(range, std::fabs(ref[m]));
    }
    MESSAGE("merged breathing in animation " << oa << ": " << t.size() << " keys over " << duration << " s, max |w - looped clip| " << err);
    CHECK(range > 0.01);
    CHECK(err < 1e-5 * std::max(1.0, range));
}

// The glTF of a baked character as bake_to_files writes it, in `mode`.
std::vector<uint8_t> breathing_gltf(const Character& c, const std::vector<uint8_t>& pnb, const std::vector<BreathSample>& clip,
                                    BreathingAnimationMode mode, bool draco, std::vector<std::string>* notes) {
    AlignedBytes img(pnb.data(), pnb.size());
    pn_baked b;
    REQUIRE(pn_baked_load(img.data(), img.size(), &b) == PN_OK);
    MorphTargets mt;
    REQUIRE(morph_targets_from_baked(b, c.vertex_count(), {}, mt));
    MorphAnimation an;
    REQUIRE(breathing_animation(b, {}, clip, an));
    GltfScene scene;
    scene.character = &c, scene.targets = &mt, scene.animation = &an;
    GltfExportOptions o;
    o.breathing_animation = mode;
    o.draco = draco;
    std::vector<uint8_t> out;
    const Status s = write_character_gltf(scene, o, out, notes);
    INFO(s.message());
    REQUIRE(s);
    return out;
}

bool has_note(const std::vector<std::string>& notes, const std::string& a, const std::string& b = "") {
    for (const std::string& n : notes)
        if (n.find(a) != std::string::npos && n.find(b) != std::string::npos) return true;
    return false;
}

// Both modes on one baked character: byte-identical source channels, the breathing animation
// separate (after the character's) or merged into each. `expect_animations` are the source
// animation indices that must survive (a source animation index equals its output index).
void check_both_modes(const std::string& label, const std::vector<uint8_t>& source, const Character& c, const std::vector<uint8_t>& pnb,
                      const std::vector<int>& expect_animations, std::vector<std::string>& notes_out,
                      std::vector<std::string>& merge_notes_out) {
    const Glb src = parse(source);
    const std::vector<BreathSample> clip = periodic_clip();
    const fs::path dir = out_dir();
    std::vector<std::string> notes;
    const std::vector<uint8_t> sep = breathing_gltf(c, pnb, clip, BreathingAnimationMode::Separate, false, &notes);
    const std::string sep_path = (dir / (label + "_separate.glb")).string(), mer_path = (dir / (label + "_merge.glb")).string();
    REQUIRE(write_file_atomic(sep_path, sep));
    const Glb gs = parse(sep);
    const size_t n = expect_animations.size();
    REQUIRE(gs.doc["animations"].size() == n + 1);
    CHECK(gs.doc["animations"][n]["name"] == "breathing");
    size_t compared = 0;
    for (size_t i = 0; i < n; ++i) {
        CHECK(gs.doc["animations"][i].value("name", std::string()) == src.doc["animations"][expect_animations[i]].value("name", std::string()));
        compared += check_channels_identical(src, expect_animations[i], gs, (int)i);
        for (const json& ch : gs.doc["animations"][i]["channels"]) CHECK(ch["target"]["path"] != "weights");
    }
    const json& ba = gs.doc["animations"][n];
    const size_t T = gs.doc["meshes"][0]["primitives"][0]["targets"].size();
    REQUIRE(T > 0);
    const std::vector<float> bt = floats(gs, ba["samplers"][0]["input"]), bw = floats(gs, ba["samplers"][0]["output"]);
    REQUIRE(bt.size() == clip.size());
    MESSAGE(label << " separate: " << sep.size() << " bytes, " << compared << " source channels byte-identical");

    std::vector<std::string> mnotes;
    const std::vector<uint8_t> mer = breathing_gltf(c, pnb, clip, BreathingAnimationMode::Merge, false, &mnotes);
    REQUIRE(write_file_atomic(mer_path, mer));
    const Glb gm = parse(mer);
    REQUIRE(gm.doc["animations"].size() == n);
    for (size_t i = 0; i < n; ++i) {
        CHECK(check_channels_identical(src, expect_animations[i], gm, (int)i) > 0);
        double duration = 0;
        for (const json& s : src.doc["animations"][expect_animations[i]]["samplers"])
            duration = std::max(duration, (double)floats(src, s["input"]).back());
        check_merged(gm, (int)i, duration, bt, bw, T);
    }
    MESSAGE(label << " merge: " << mer.size() << " bytes");
    pneuma_test::check_gltf_valid({sep_path, mer_path});
    check_plays_in_threejs({sep_path, mer_path});
    notes_out = notes;
    merge_notes_out = mnotes;
}

}  // namespace

TEST_CASE("bake: glTF output keeps a generated skinned character's animations (LINEAR, STEP, CUBICSPLINE, sparse), breathing separate or merged") {
    // Made and baked once for all subcases (doctest runs the case body again for each).
    struct Baked {
        std::vector<uint8_t> source;
        std::string path;
        Character c;
        BakeResult r;
    };
    static const Baked baked = [] {
        Baked b;
        b.source = animated_character(pneuma_test::skinned_test_body());
        b.path = (source_dir() / "animated_source.glb").string();
        REQUIRE(write_file_atomic(b.path, b.source));
        REQUIRE(import_character(b.path, {}, b.c));
        REQUIRE(bake_character(make_synthetic_model(), b.c, {}, {}, b.r));
        return b;
    }();
    const std::vector<uint8_t>& source = baked.source;
    const std::string& path = baked.path;
    const Character& c = baked.c;
    const BakeResult& r = baked.r;
    const fs::path dir = out_dir();

    SUBCASE("both modes: the source channels byte for byte, the breathing separate or merged, and the notes") {
        std::vector<std::string> notes, mnotes;
        check_both_modes("animated", source, c, r.pnb, {0, 1}, notes, mnotes);
        for (const std::string& n : notes) MESSAGE("note: " << n);
        // The walk's weights channel on the body (which gets the breathing targets) is dropped with
        // the reason; the Face animation, nothing but a weights channel, goes with it.
        CHECK(has_note(notes, "animations[0] 'Walk'", "weights channel of node 20 is dropped: the node's mesh gets the breathing"));
        CHECK(has_note(notes, "animations[2] 'Face' left out"));
        CHECK(has_note(notes, "2 animation(s) of the character kept (6 channels, breathing as its own animation)"));
        // Merged, a walk that is not a whole number of breaths long restarts the breath where it loops.
        CHECK(has_note(mnotes, "animations[0] 'Walk' (2.00 s) holds 2.50 loops of the 0.80 s breathing clip"));
        CHECK(has_note(mnotes, "animations[1] 'Idle' (3.30 s) holds 4.12 loops"));
        CHECK(has_note(mnotes, "2 animation(s) of the character kept (6 channels, each with the breathing weights merged in)"));
    }
    SUBCASE("Draco: the animations come through unchanged") {
        const std::vector<uint8_t> d = breathing_gltf(c, r.pnb, periodic_clip(), BreathingAnimationMode::Separate, true, nullptr);
        REQUIRE(write_file_atomic((dir / "animated_draco.glb").string(), d));
        pneuma_test::check_gltf_valid({(dir / "animated_draco.glb").string()});  // the validator cannot look inside the Draco data
        const Glb src = parse(source), g = parse(d);
        CHECK(g.doc["extensionsRequired"][0] == "KHR_draco_mesh_compression");
        REQUIRE(g.doc["animations"].size() == 3);
        CHECK(check_channels_identical(src, 0, g, 0) == 5);
        CHECK(check_channels_identical(src, 1, g, 1) == 1);
        Character back;
        REQUIRE(import_character((dir / "animated_draco.glb").string(), {}, back));
        CHECK(back.vertex_count() == c.vertex_count());
    }
    SUBCASE("preview GLB: the posed character keeps the animations, no weights channel") {
        const std::string pnb = (dir / "animated.pnb").string(), posed = (dir / "animated_preview.glb").string();
        REQUIRE(write_file_atomic(pnb, r.pnb));
        PreviewOptions po;
        po.v = 2.f;
        std::vector<std::string> pnotes;
        REQUIRE(preview_to_file(pnb, path, posed, po, {}, &pnotes));
        pneuma_test::check_gltf_valid({posed});
        const Glb src = parse(source), g = parse(read_bytes(posed));
        REQUIRE(g.doc["animations"].size() == 2);
        CHECK(check_channels_identical(src, 0, g, 0) == 5);
        CHECK(check_channels_identical(src, 1, g, 1) == 1);
        CHECK(has_note(pnotes, "the file's own morph targets are not carried over"));
        fs::remove(pnb);
    }
    SUBCASE("pneuma-bake bake --breathing-animation merge") {
        const std::string pnb = (dir / "animated_cli.pnb").string(), glb = (dir / "animated_cli_merge.glb").string();
        const std::string csv = (dir / "animated_cli_clip.csv").string();
        std::string text = "time_s,s,v\n";
        for (const BreathSample& b : periodic_clip()) text += std::to_string(b.time_s) + "," + std::to_string(b.s) + "," + std::to_string(b.v) + "\n";
        REQUIRE(write_file_atomic(csv, text));
        const pneuma_test::ToolRun bad = pneuma_test::run_tool("bake --model synthetic --character " + path + " --out " + pnb +
                                                               " --breathing-animation both");
        CHECK(bad.code == 2);  // a bad command line
        CHECK(bad.out.find("--breathing-animation: both not in {separate,merge}") != std::string::npos);
        const pneuma_test::ToolRun ok = pneuma_test::run_tool("bake --model synthetic --character " + path + " --out " + pnb + " --gltf " +
                                                              glb + " --clip " + csv + " --breathing-animation merge --quiet");
        INFO(ok.out);
        REQUIRE(ok.code == 0);
        const Glb src = parse(source), g = parse(read_bytes(glb));
        REQUIRE(g.doc["animations"].size() == 2);
        CHECK(check_channels_identical(src, 0, g, 0) == 5);
        CHECK(g.doc["animations"][0]["channels"].size() == 6);  // 5 of the walk + the breathing weights
        pneuma_test::check_gltf_valid({glb});
        check_plays_in_threejs({glb});
        fs::remove(pnb), fs::remove(csv);
    }
}

TEST_CASE("bake: glTF output keeps CesiumMan's walk byte for byte, breathing separate or merged (from ../shared/data, required under CI=true)") {
    const fs::path src = fs::path(PNEUMA_SHARED_DATA) / "characters" / "CesiumMan.glb";
    if (!fs::exists(src)) return pneuma_test::skip(src.string() + " is absent");
    Character c;
    REQUIRE(import_character(src.string(), {}, c));
    BakeResult r;
    REQUIRE(bake_character(make_synthetic_model(), c, {}, {}, r));
    std::vector<std::string> notes, mnotes;
    check_both_modes("cesium", read_bytes(src), c, r.pnb, {0}, notes, mnotes);
    CHECK(has_note(notes, "1 animation(s) of the character kept (57 channels"));
}

TEST_CASE("bake: glTF import leaves out animation channels that are not valid glTF 2.0, naming each, and the output validates") {
    const BreathingModelView body = pneuma_test::skinned_test_body();
    Glb g = parse(animated_character(body));
    // A node with a matrix, which glTF animation cannot target.
    g.doc["nodes"].push_back({{"name", "Prop"}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 1}}});
    const int prop = (int)g.doc["nodes"].size() - 1;
    g.doc["scenes"][0]["nodes"].push_back(prop);
    const std::vector<float> t5 = {0.f, 0.5f, 1.f, 1.5f, 2.f}, down = {0.f, 1.f, 0.5f}, negative = {-0.5f, 0.f, 1.f};
    const int in5 = add_accessor(g, t5, 5126, "SCALAR", 1), in_down = add_accessor(g, down, 5126, "SCALAR", 1);
    const int in_neg = add_accessor(g, negative, 5126, "SCALAR", 1);
    std::vector<float> q5, q3, v5(15, 0.f);
    for (int i = 0; i < 5; ++i) q5.insert(q5.end(), {0.f, 0.f, 0.f, 1.f});
    for (int i = 0; i < 3; ++i) q3.insert(q3.end(), {0.f, 0.f, 0.f, 1.f});
    const int rot5 = add_accessor(g, q5, 5126, "VEC4", 4), rot3 = add_accessor(g, q3, 5126, "VEC4", 4);
    const int vec5 = add_accessor(g, v5, 5126, "VEC3", 3);
    const std::vector<int16_t> s5(15, 0);
    const int short5 = add_accessor(g, s5, 5122, "VEC3", 3, true);
    // A sparse accessor of a billion zeros (no bufferView): refused before anything is allocated.
    const std::vector<uint8_t> one_index = {0};
    g.doc["accessors"].push_back({{"componentType", 5126}, {"count", 1000000000}, {"type", "VEC4"},
                                  {"sparse", {{"count", 1},
                                              {"indices", {{"bufferView", add_view(g, one_index.data(), 1)}, {"componentType", 5121}}},
                                              {"values", {{"bufferView", add_view(g, q5.data(), 16)}}}}}});
    const int huge = (int)g.doc["accessors"].size() - 1;
    struct Bad {
        int input, output;
        const char* interp;
        int node;
        const char* path;
        std::string why;  // the note's reason ("" = kept)
    };
    const Bad bad[] = {
        {in5, rot5, "LINEAR", 6, "rotation", ""},
        {in5, rot5, "BEZIER", 7, "rotation", "samplers[1]: interpolation 'BEZIER' is not LINEAR, STEP or CUBICSPLINE"},
        {in_down, rot3, "LINEAR", 8, "rotation", "samplers[2]: input time 2 does not increase"},
        {in5, rot3, "LINEAR", 9, "rotation", "samplers[3]: the output has 3 elements, 5 keys need 5"},
        {in5, rot5, "LINEAR", 99, "rotation", "its target node 99 does not exist"},
        {in5, rot5, "LINEAR", 10, "pointer", "path 'pointer' is not translation, rotation, scale or weights"},
        {in5, rot5, "LINEAR", 6, "rotation", "an earlier channel of the animation has the same target"},
        {in5, short5, "LINEAR", 11, "translation", "samplers[7]: the output's component type is not allowed for translation"},
        {9999, rot5, "LINEAR", 12, "rotation", "samplers[8]: accessors[9999] does not exist"},
        {in_neg, rot3, "LINEAR", 13, "rotation", "samplers[9]: input time 0 is negative or not finite"},
        {in5, vec5, "LINEAR", prop, "translation", "its node has a matrix, which glTF does not animate"},
        {in5, huge, "LINEAR", 15, "rotation", "samplers[11]: accessors[" + std::to_string(huge) + "]: a sparse accessor of 1000000000 elements"},
    };
    json an = {{"name", "Bad"}, {"samplers", json::array()}, {"channels", json::array()}};
    for (const Bad& b : bad) {
        an["samplers"].push_back({{"input", b.input}, {"output", b.output}, {"interpolation", b.interp}});
        an["channels"].push_back({{"sampler", an["samplers"].size() - 1}, {"target", {{"node", b.node}, {"path", b.path}}}});
    }
    an["channels"].push_back({{"sampler", 99}, {"target", {{"node", 14}, {"path", "rotation"}}}});
    g.doc["animations"].push_back(an);
    g.doc["animations"].push_back({{"name", "AllBad"},
                                   {"samplers", {{{"input", in_down}, {"output", rot3}}}},
                                   {"channels", {{{"sampler", 0}, {"target", {{"node", 6}, {"path", "rotation"}}}}}}});
    const fs::path dir = out_dir();
    const std::string path = (source_dir() / "bad_animations_source.glb").string();
    REQUIRE(write_file_atomic(path, serialise(g)));
    Character c;
    REQUIRE(import_character(path, {}, c));
    auto warned = [&](const std::string& a, const std::string& b) {
        for (const std::string& w : c.warnings)
            if (w.find(a) != std::string::npos && w.find(b) != std::string::npos) return true;
        return false;
    };
    for (size_t i = 0; i < std::size(bad); ++i) {
        const std::string ch = "animations[3] 'Bad'.channels[" + std::to_string(i) + "]";
        INFO(ch << ": " << bad[i].why);
        if (!bad[i].why.empty()) CHECK(warned(ch, "left out: " + bad[i].why));
        else CHECK(!warned(ch, "left out"));
    }
    CHECK(warned("animations[3] 'Bad'.channels[12]", "left out: sampler 99 does not exist"));
    CHECK(warned("animations[4] 'AllBad' left out", "none of its 1 channels can be kept"));
    // The output: Walk, Idle and what is left of Bad (Face animates only weights), valid glTF.
    GltfScene scene;
    scene.character = &c;
    std::vector<uint8_t> out;
    std::vector<std::string> notes;
    REQUIRE(write_character_gltf(scene, {}, out, &notes));
    REQUIRE(write_file_atomic((dir / "bad_animations_output.glb").string(), out));
    pneuma_test::check_gltf_valid({(dir / "bad_animations_output.glb").string()});
    const Glb o = parse(out);
    REQUIRE(o.doc["animations"].size() == 3);
    CHECK(o.doc["animations"][2]["name"] == "Bad");
    REQUIRE(o.doc["animations"][2]["channels"].size() == 1);
    CHECK(o.doc["animations"][2]["samplers"].size() == 1);
    CHECK(check_channels_identical(g, 0, o, 0) == 5);
    CHECK(has_note(notes, "'Bad'.channels[1]", "BEZIER"));  // the import's notes reach the writer's
    CHECK(has_note(notes, "animations[2] 'Face': the weights channel of node 20 is dropped: the file's own morph targets are not carried over"));
}
