// Wavefront OBJ import: our own reader, validating every number and index.
//
// One vertex per `v` line, in file order (so the flattened order is the OBJ's, which is what
// shape targets such as MakeHuman's index); polygons are fan-triangulated; `vn`/`vt` are taken
// per position from the first face corner that names them (a texture seam keeps the first uv);
// `o`/`g` start groups, recorded as index ranges of the one primitive.
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "character_internal.hpp"

namespace pneuma::baker::detail {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

std::string_view next_token(std::string_view& s) {
    s = trim(s);
    size_t e = 0;
    while (e < s.size() && s[e] != ' ' && s[e] != '\t') ++e;
    std::string_view t = s.substr(0, e);
    s.remove_prefix(e);
    return t;
}

bool parse_float(std::string_view t, double& out) {
    if (t.empty()) return false;
    if (t.front() == '+') t.remove_prefix(1);
    auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool parse_int(std::string_view t, int64_t& out) {
    if (t.empty()) return false;
    auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

}  // namespace

Status import_obj(std::span<const uint8_t> bytes, const std::string& name, const ImportOptions& options, Character& out) {
    std::vector<double> pos, tex, nrm;
    std::vector<int64_t> vt_of, vn_of;  // per position: first referenced vt / vn (-1 none)
    std::vector<uint32_t> tri;
    CharacterPrimitive prim;
    prim.name = file_stem(name);
    prim.node = prim.mesh = prim.primitive = -1;
    bool any_vt = false, any_vn = false;
    std::string group_name;
    uint32_t group_start = 0;
    auto close_group = [&] {
        if (tri.size() > group_start) prim.groups.push_back({group_name.empty() ? "default" : group_name, group_start,
                                                              (uint32_t)tri.size() - group_start});
        group_start = (uint32_t)tri.size();
    };
    std::string_view text((const char*)bytes.data(), bytes.size());
    size_t line_no = 0, skipped_lines = 0;
    std::vector<int64_t> corner_v, corner_t, corner_n;
    while (!text.empty()) {
        ++line_no;
        const size_t nl = text.find('\n');
        std::string_view line = text.substr(0, nl);
        text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
        if (line.find('\0') != std::string_view::npos) return Status::error(name + ":" + std::to_string(line_no) + ": NUL byte: not a text OBJ file");
        line = trim(line);
        if (line.empty() || line.front() == '#') continue;
        const std::string at = name + ":" + std::to_string(line_no);
        std::string_view rest = line;
        const std::string_view kw = next_token(rest);
        if (kw == "v" || kw == "vn" || kw == "vt") {
            const int need = kw == "vt" ? 2 : 3;
            double c[3] = {0, 0, 0};
            for (int k = 0; k < need; ++k) {
                const std::string_view t = next_token(rest);
                if (!parse_float(t, c[k]))
                    return Status::error(at + ": '" + std::string(kw) + "' needs " + std::to_string(need) + " numbers, got '" +
                                         std::string(t) + "'");
                if (!std::isfinite(c[k])) return Status::error(at + ": '" + std::string(kw) + "' coordinate is not finite");
            }
            if (kw == "v") {
                if (pos.size() / 3 >= options.max_vertices)
                    return Status::error(at + ": more than " + std::to_string(options.max_vertices) + " vertices");
                pos.insert(pos.end(), c, c + 3);
                vt_of.push_back(-1);
                vn_of.push_back(-1);
            } else if (kw == "vn") {
                nrm.insert(nrm.end(), c, c + 3);
            } else {
                tex.insert(tex.end(), c, c + 2);
            }
        } else if (kw == "f") {
            corner_v.clear(), corner_t.clear(), corner_n.clear();
            while (true) {
                const std::string_view t = next_token(rest);
                if (t.empty()) break;
                int64_t ids[3] = {0, 0, 0};
                size_t part = 0, b = 0;
                for (size_t i = 0; i <= t.size(); ++i) {
                    if (i == t.size() || t[i] == '/') {
                        if (part > 2) return Status::error(at + ": face corner '" + std::string(t) + "' has more than 3 parts");
                        const std::string_view num = t.substr(b, i - b);
                        if (!num.empty() && !parse_int(num, ids[part]))
                            return Status::error(at + ": face corner '" + std::string(t) + "' is not v[/vt][/vn]");
                        if (part == 0 && num.empty()) return Status::error(at + ": face corner '" + std::string(t) + "' has no vertex index");
                        ++part;
                        b = i + 1;
                    }
                }
                const int64_t counts[3] = {(int64_t)pos.size() / 3, (int64_t)tex.size() / 2, (int64_t)nrm.size() / 3};
                const char* what[3] = {"vertex", "texture coordinate", "normal"};
                for (int k = 0; k < 3; ++k) {
                    if (ids[k] == 0) {
                        if (k == 0) return Status::error(at + ": face vertex index 0 (OBJ indices start at 1)");
                        ids[k] = -1;
                        continue;
                    }
                    int64_t r = ids[k] > 0 ? ids[k] - 1 : counts[k] + ids[k];
                    if (r < 0 || r >= counts[k])
                        return Status::error(at + ": face " + what[k] + " index " + std::to_string(ids[k]) + " is out of range (" +
                                             std::to_string(counts[k]) + " defined so far)");
                    ids[k] = r;
                }
                corner_v.push_back(ids[0]), corner_t.push_back(ids[1]), corner_n.push_back(ids[2]);
            }
            if (corner_v.size() < 3) return Status::error(at + ": a face needs at least 3 vertices, got " + std::to_string(corner_v.size()));
            for (size_t k = 0; k < corner_v.size(); ++k) {
                if (corner_t[k] >= 0 && vt_of[corner_v[k]] < 0) vt_of[corner_v[k]] = corner_t[k], any_vt = true;
                if (corner_n[k] >= 0 && vn_of[corner_v[k]] < 0) vn_of[corner_v[k]] = corner_n[k], any_vn = true;
            }
            for (size_t k = 2; k < corner_v.size(); ++k) {
                if (tri.size() / 3 >= options.max_triangles)
                    return Status::error(at + ": more than " + std::to_string(options.max_triangles) + " triangles");
                tri.insert(tri.end(), {(uint32_t)corner_v[0], (uint32_t)corner_v[k - 1], (uint32_t)corner_v[k]});
            }
        } else if (kw == "o" || kw == "g") {
            close_group();
            group_name = std::string(trim(rest));
        } else if (kw == "s" || kw == "usemtl" || kw == "mtllib" || kw == "vp") {
            // Smoothing groups, materials and parameter-space vertices do not affect the geometry.
        } else if (kw == "l" || kw == "p") {
            ++skipped_lines;
        } else {
            return Status::error(at + ": unknown OBJ statement '" + std::string(kw.substr(0, 32)) + "'");
        }
    }
    close_group();
    if (skipped_lines) out.warnings.push_back(name + ": " + std::to_string(skipped_lines) + " line/point elements skipped");
    if (pos.empty()) return Status::error(name + ": no vertices ('v' lines)");
    if (tri.empty()) return Status::error(name + ": no faces ('f' lines): nothing to deform");
    const size_t n = pos.size() / 3;
    prim.first_vertex = 0, prim.vertex_count = (uint32_t)n;
    prim.first_index = 0, prim.index_count = (uint32_t)tri.size();
    prim.has_texcoords = any_vt;
    // Normals from the file only when every vertex that lies on a face has one.
    std::vector<char> used(n, 0);
    for (uint32_t t : tri) used[t] = 1;
    bool all_vn = any_vn;
    for (size_t v = 0; v < n && all_vn; ++v)
        if (used[v] && vn_of[v] < 0) all_vn = false;
    prim.has_normals = all_vn;
    if (any_vn && !all_vn) out.warnings.push_back(name + ": some face corners have no normal: all normals recomputed");

    out.positions.resize(n * 3);
    out.normals.assign(n * 3, 0.f);
    out.texcoords.assign(n * 2, 0.f);
    out.joints.assign(n * 4, 0);
    out.weights.assign(n * 4, 0.f);
    for (size_t i = 0; i < n * 3; ++i) out.positions[i] = (float)pos[i];
    if (all_vn) {
        for (size_t v = 0; v < n; ++v) {
            Vec3 nv{0, 1, 0};
            if (vn_of[v] >= 0) nv = {nrm[vn_of[v] * 3], nrm[vn_of[v] * 3 + 1], nrm[vn_of[v] * 3 + 2]};
            const double len = length(nv);
            if (!(len > 0)) nv = {0, 1, 0};
            else nv = {nv[0] / len, nv[1] / len, nv[2] / len};
            for (int k = 0; k < 3; ++k) out.normals[v * 3 + k] = (float)nv[k];
        }
    } else {
        compute_normals(out.positions, tri, 0, (uint32_t)n, out.normals);
    }
    for (size_t v = 0; v < n; ++v)
        if (vt_of[v] >= 0) out.texcoords[v * 2] = (float)tex[vt_of[v] * 2], out.texcoords[v * 2 + 1] = (float)tex[vt_of[v] * 2 + 1];
    out.source_positions = out.positions;
    out.source_normals = out.normals;
    out.to_normalised.resize(n * 9);
    for (size_t v = 0; v < n; ++v) {
        const Mat3 I = mat3_identity();
        for (int k = 0; k < 9; ++k) out.to_normalised[v * 9 + k] = (float)I[k];
    }
    out.indices = std::move(tri);
    out.primitives.push_back(std::move(prim));
    return {};
}

}  // namespace pneuma::baker::detail
