// Test characters and generated variants (character_variants.hpp).
#include "character_variants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace pneuma::test {

namespace fs = std::filesystem;

namespace {

// One primitive of a GLB written by the tests: positions and triangles (local indices).
struct GlbPrimitive {
    std::vector<float> xyz;
    std::vector<uint32_t> tri;
};

// A minimal glTF 2.0 binary: one mesh and one node per primitive, POSITION and indices only.
bool write_glb(const std::string& path, const std::vector<GlbPrimitive>& prims) {
    nlohmann::json j;
    j["asset"] = {{"version", "2.0"}, {"generator", "pneuma tests (character_variants.cpp)"}};
    std::vector<uint8_t> bin;
    auto put = [&](const void* p, size_t n) {
        const size_t o = bin.size();
        bin.resize(o + n);
        std::memcpy(bin.data() + o, p, n);
        while (bin.size() % 4) bin.push_back(0);
        return o;
    };
    j["scenes"] = {{{"nodes", nlohmann::json::array()}}};
    j["scene"] = 0;
    for (size_t p = 0; p < prims.size(); ++p) {
        const GlbPrimitive& g = prims[p];
        const size_t n = g.xyz.size() / 3;
        float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (size_t i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], g.xyz[i * 3 + k]), hi[k] = std::max(hi[k], g.xyz[i * 3 + k]);
        const size_t po = put(g.xyz.data(), g.xyz.size() * 4), io = put(g.tri.data(), g.tri.size() * 4);
        const int bv = (int)j["bufferViews"].size();
        j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", po}, {"byteLength", g.xyz.size() * 4}, {"target", 34962}});
        j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", io}, {"byteLength", g.tri.size() * 4}, {"target", 34963}});
        const int acc = (int)j["accessors"].size();
        j["accessors"].push_back({{"bufferView", bv}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"},
                                  {"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}});
        j["accessors"].push_back({{"bufferView", bv + 1}, {"componentType", 5125}, {"count", g.tri.size()}, {"type", "SCALAR"}});
        j["meshes"].push_back({{"name", "part" + std::to_string(p)},
                               {"primitives", {{{"attributes", {{"POSITION", acc}}}, {"indices", acc + 1}, {"mode", 4}}}}});
        j["nodes"].push_back({{"name", "part" + std::to_string(p)}, {"mesh", (int)p}});
        j["scenes"][0]["nodes"].push_back((int)p);
    }
    j["buffers"] = {{{"byteLength", bin.size()}}};
    std::string js = j.dump();
    while (js.size() % 4) js.push_back(' ');
    std::ofstream f(path, std::ios::binary);
    auto u32 = [&](uint32_t v) { f.write((const char*)&v, 4); };
    u32(0x46546C67u), u32(2), u32((uint32_t)(12 + 8 + js.size() + 8 + bin.size()));
    u32((uint32_t)js.size()), u32(0x4E4F534Au);
    f.write(js.data(), (std::streamsize)js.size());
    u32((uint32_t)bin.size()), u32(0x004E4942u);
    f.write((const char*)bin.data(), (std::streamsize)bin.size());
    return (bool)f;
}

bool write_obj(const std::string& path, const std::vector<float>& xyz, const std::vector<uint32_t>& tri) {
    std::ofstream f(path);
    char b[96];
    for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
        std::snprintf(b, sizeof b, "v %.7g %.7g %.7g\n", xyz[i], xyz[i + 1], xyz[i + 2]);
        f << b;
    }
    for (size_t t = 0; t + 2 < tri.size(); t += 3) f << "f " << tri[t] + 1 << ' ' << tri[t + 1] + 1 << ' ' << tri[t + 2] + 1 << '\n';
    return (bool)f;
}

// The triangles of `tri` selected by `keep`, re-indexed over the vertices they use (in order).
GlbPrimitive sub_mesh(const SimpleMesh& m, const std::vector<uint8_t>& keep) {
    GlbPrimitive p;
    std::vector<int64_t> map(m.xyz.size() / 3, -1);
    std::vector<uint32_t> used;
    for (size_t t = 0; t < m.tri.size() / 3; ++t) {
        if (!keep[t]) continue;
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = m.tri[t * 3 + k];
            if (map[v] < 0) map[v] = (int64_t)used.size(), used.push_back(v);
            p.tri.push_back((uint32_t)map[v]);
        }
    }
    // Vertices in their original order (the importer keeps the file's order).
    std::vector<uint32_t> sorted = used;
    std::sort(sorted.begin(), sorted.end());
    std::vector<uint32_t> rank(m.xyz.size() / 3);
    for (size_t i = 0; i < sorted.size(); ++i) rank[sorted[i]] = (uint32_t)i;
    for (uint32_t& i : p.tri) i = rank[used[i]];
    for (uint32_t v : sorted) p.xyz.insert(p.xyz.end(), {m.xyz[v * 3], m.xyz[v * 3 + 1], m.xyz[v * 3 + 2]});
    return p;
}

// Positions in another frame: file = R^T * normalised * units (R row-major, normalised = R file / units).
std::vector<float> to_frame(const std::vector<float>& x, const std::array<double, 9>& R, double units) {
    std::vector<float> out(x.size());
    for (size_t i = 0; i + 2 < x.size(); i += 3)
        for (int a = 0; a < 3; ++a)
            out[i + a] = (float)(units * (R[0 * 3 + a] * x[i] + R[1 * 3 + a] * x[i + 1] + R[2 * 3 + a] * x[i + 2]));
    return out;
}

double lowest_y(const std::vector<float>& x) {
    double lo = INFINITY;
    for (size_t i = 1; i < x.size(); i += 3) lo = std::min(lo, (double)x[i]);
    return lo;
}
double highest_y(const std::vector<float>& x) {
    double hi = -INFINITY;
    for (size_t i = 1; i < x.size(); i += 3) hi = std::max(hi, (double)x[i]);
    return hi;
}

// Triangles whose centroid lies above `y` (normalised frame).
std::vector<uint8_t> above(const SimpleMesh& m, double y) {
    std::vector<uint8_t> k(m.tri.size() / 3);
    for (size_t t = 0; t < k.size(); ++t) {
        double c = 0;
        for (int j = 0; j < 3; ++j) c += m.xyz[m.tri[t * 3 + j] * 3 + 1] / 3.0;
        k[t] = c > y;
    }
    return k;
}

std::vector<uint8_t> inverted(std::vector<uint8_t> k) {
    for (uint8_t& x : k) x = !x;
    return k;
}

}  // namespace

SimpleMesh read_makehuman_body(const std::string& shared_data, SimpleMesh* tights) {
    SimpleMesh body;
    std::ifstream f(shared_data + "/makehuman/3dobjs/base.obj");
    if (!f) return body;
    std::vector<float> v;
    std::string line, group;
    std::vector<uint32_t> body_faces, tights_faces;
    while (std::getline(f, line)) {
        if (line.rfind("v ", 0) == 0) {
            float x, y, z;
            std::sscanf(line.c_str() + 2, "%f %f %f", &x, &y, &z);
            v.insert(v.end(), {x * 0.1f, y * 0.1f, z * 0.1f});  // decimetres -> metres
        } else if (line.rfind("g ", 0) == 0) {
            group = line.substr(2);
        } else if (line.rfind("f ", 0) == 0 && (group == "body" || group == "helper-tights")) {
            std::istringstream is(line.substr(2));
            std::string tok;
            std::vector<uint32_t> idx;
            while (is >> tok) idx.push_back((uint32_t)std::atoi(tok.c_str()) - 1);
            std::vector<uint32_t>& out = group == "body" ? body_faces : tights_faces;
            for (size_t k = 1; k + 1 < idx.size(); ++k) out.insert(out.end(), {idx[0], idx[k], idx[k + 1]});
        }
    }
    const uint32_t body_vertices = 13380;  // data/README.md
    body.xyz.assign(v.begin(), v.begin() + std::min<size_t>(v.size(), body_vertices * 3));
    body.tri = body_faces;
    if (tights) {
        // The tights' own vertices, re-indexed from 0.
        uint32_t lo = UINT32_MAX, hi = 0;
        for (uint32_t i : tights_faces) lo = std::min(lo, i), hi = std::max(hi, i);
        tights->xyz.assign(v.begin() + size_t(lo) * 3, v.begin() + size_t(hi + 1) * 3);
        tights->tri = tights_faces;
        for (uint32_t& i : tights->tri) i -= lo;
    }
    return body;
}

std::vector<float> to_file_frame(const TestCharacter& c, const std::vector<float>& d) {
    return to_frame(d, c.R, c.units_per_m);
}

std::vector<TestCharacter> make_test_characters(const std::string& shared, const std::string& dir, std::vector<std::string>* missing) {
    std::vector<TestCharacter> out;
    fs::create_directories(dir);
    for (const char* name : {"CesiumMan", "RiggedFigure"}) {
        const std::string p = shared + "/characters/" + name + ".glb";
        if (!fs::exists(p)) {
            if (missing) missing->push_back(p);
            continue;
        }
        TestCharacter c;
        c.name = name;
        c.path = p;
        c.what = std::string("GLB, skinned, from ../shared/data (") + (std::string(name) == "CesiumMan" ? "walk cycle, textured" : "coarse") + ")";
        out.push_back(c);
    }
    SimpleMesh tights;
    const SimpleMesh body = read_makehuman_body(shared, &tights);
    if (body.xyz.empty()) {
        if (missing) missing->push_back(shared + "/makehuman/3dobjs/base.obj");
        return out;
    }
    const double y0 = lowest_y(body.xyz), H = highest_y(body.xyz) - y0;
    const std::vector<uint8_t> head = above(body, y0 + 0.86 * H), rest = inverted(head);
    {
        TestCharacter c;
        c.name = "MakeHuman body";
        c.what = "OBJ, metres, +Y up, one primitive";
        c.path = dir + "/makehuman_m_yup.obj";
        write_obj(c.path, body.xyz, body.tri);
        c.file_xyz = body.xyz;
        out.push_back(c);
    }
    {
        // Z up (+Z up, -Y forward, as Blender exports without axis conversion), centimetres, the
        // head and the body as two primitives (the seam's vertices duplicated).
        TestCharacter c;
        c.name = "MakeHuman, cm, Z up, 2 primitives";
        c.what = "GLB, centimetres, +Z up, head and body primitives, no skin";
        c.path = dir + "/makehuman_cm_zup_2prim.glb";
        c.R = {1, 0, 0, 0, 0, 1, 0, -1, 0};
        c.units_per_m = 100;
        GlbPrimitive h = sub_mesh(body, head), b = sub_mesh(body, rest);
        h.xyz = to_frame(h.xyz, c.R, c.units_per_m), b.xyz = to_frame(b.xyz, c.R, c.units_per_m);
        write_glb(c.path, {b, h});
        c.file_xyz = b.xyz;
        c.file_xyz.insert(c.file_xyz.end(), h.xyz.begin(), h.xyz.end());
        out.push_back(c);
        // The same through Debian's Draco transcoder (it may reorder vertices: measured in the
        // importer's normalised frame).
        const std::string draco = dir + "/makehuman_cm_zup_2prim_draco.glb";
        const std::string cmd = "draco_transcoder -i '" + c.path + "' -o '" + draco + "' >/dev/null 2>&1";
        if (std::system(cmd.c_str()) == 0 && fs::exists(draco)) {
            TestCharacter d;
            d.name = "MakeHuman, cm, Z up, 2 primitives, Draco";
            d.what = "GLB with KHR_draco_mesh_compression (draco_transcoder), centimetres, +Z up";
            d.path = draco;
            out.push_back(d);
        } else if (missing) {
            missing->push_back("draco_transcoder (Debian package draco)");
        }
    }
    {
        // Inches, +X up, facing -Y.
        TestCharacter c;
        c.name = "MakeHuman, inches, X up";
        c.what = "OBJ, inches, +X up, -Y forward";
        c.path = dir + "/makehuman_in_xup.obj";
        c.R = {0, 0, -1, 1, 0, 0, 0, -1, 0};
        c.units_per_m = 1 / 0.0254;
        c.file_xyz = to_frame(body.xyz, c.R, c.units_per_m);
        write_obj(c.path, c.file_xyz, body.tri);
        out.push_back(c);
    }
    {
        // Body and clothes (MakeHuman's tights helper, an open surface over the hips and legs).
        TestCharacter c;
        c.name = "MakeHuman body + tights";
        c.what = "GLB, metres, +Y up, body and tights primitives";
        c.path = dir + "/makehuman_tights.glb";
        GlbPrimitive b{body.xyz, body.tri}, t{tights.xyz, tights.tri};
        write_glb(c.path, {b, t});
        c.file_xyz = body.xyz;
        c.file_xyz.insert(c.file_xyz.end(), tights.xyz.begin(), tights.xyz.end());
        c.body_triangles = body.tri;
        out.push_back(c);
    }
    {
        // The head as a separate mesh that does not share the body's neck vertices (its own copy,
        // shrunk by 1% about the neck so nothing welds): the body has an open neck the
        // measurement must cap, the head an open bottom.
        TestCharacter c;
        c.name = "MakeHuman, separate head (open neck)";
        c.what = "GLB, metres, +Y up, body with an open neck + a separate head mesh";
        c.path = dir + "/makehuman_open_neck.glb";
        GlbPrimitive b = sub_mesh(body, rest), h = sub_mesh(body, head);
        double cx = 0, cy = 0, cz = 0;
        const size_t nh = h.xyz.size() / 3;
        for (size_t i = 0; i < nh; ++i) cx += h.xyz[i * 3] / nh, cy += h.xyz[i * 3 + 1] / nh, cz += h.xyz[i * 3 + 2] / nh;
        for (size_t i = 0; i < nh; ++i) {
            h.xyz[i * 3] = (float)(cx + 0.99 * (h.xyz[i * 3] - cx));
            h.xyz[i * 3 + 1] = (float)(cy + 0.99 * (h.xyz[i * 3 + 1] - cy));
            h.xyz[i * 3 + 2] = (float)(cz + 0.99 * (h.xyz[i * 3 + 2] - cz));
        }
        write_glb(c.path, {b, h});
        c.file_xyz = b.xyz;
        c.file_xyz.insert(c.file_xyz.end(), h.xyz.begin(), h.xyz.end());
        c.body_triangles = b.tri;
        c.shape_triangles = b.tri;
        const uint32_t nb = (uint32_t)(b.xyz.size() / 3);
        for (uint32_t i : h.tri) c.shape_triangles.push_back(nb + i);
        out.push_back(c);
    }
    return out;
}

}  // namespace pneuma::test
