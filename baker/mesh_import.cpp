// User templates: OBJ reading, normalisation, hole closing and automatic joints (see
// mesh_import.hpp). Height ratios (fractions of stature H) are ANSUR II means (Gordon et al.
// 2014, calc in ../shared/ANTHROPOMETRY.md sec. 1 and 4) and Winter (2009) fig. 4.1:
// hip joint 0.53 H, knee 0.285 H, ankle 0.039 H, navel 0.601 H, 10th rib 0.638 H, xiphoid
// ~0.72 H, nipple 0.735 H, suprasternale 0.819 H, acromion 0.82 H, chin 0.87 H; upper arm
// 0.186 H, forearm 0.146 H.
#include "pneuma/baker/mesh_import.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "pneuma/baker/io.hpp"

namespace pneuma::baker {

namespace {

// Boundary loops of a triangle mesh as chains of directed edges (a -> b as in the face).
std::vector<std::vector<std::array<uint32_t, 2>>> boundary_loops(const TriMesh& m) {
    std::map<std::pair<uint32_t, uint32_t>, int> count;
    for (const Triangle& t : m.triangles)
        for (int i = 0; i < 3; ++i) {
            const uint32_t a = t[i], b = t[(i + 1) % 3];
            ++count[{std::min(a, b), std::max(a, b)}];
        }
    std::map<uint32_t, uint32_t> next;  // a -> b for boundary edges
    for (const Triangle& t : m.triangles)
        for (int i = 0; i < 3; ++i) {
            const uint32_t a = t[i], b = t[(i + 1) % 3];
            if (count[{std::min(a, b), std::max(a, b)}] == 1) next[a] = b;
        }
    std::vector<std::vector<std::array<uint32_t, 2>>> loops;
    while (!next.empty()) {
        std::vector<std::array<uint32_t, 2>> loop;
        uint32_t start = next.begin()->first, a = start;
        for (size_t guard = 0; guard <= m.positions.size(); ++guard) {
            auto it = next.find(a);
            if (it == next.end()) break;
            const uint32_t b = it->second;
            next.erase(it);
            loop.push_back({a, b});
            a = b;
            if (a == start) break;
        }
        if (!loop.empty()) loops.push_back(std::move(loop));
    }
    return loops;
}

double slice_mean(const std::vector<Vec3>& P, double y, double tol, double xlo, double xhi, double* z_out = nullptr) {
    double sx = 0, sz = 0;
    int n = 0;
    for (const Vec3& p : P)
        if (std::fabs(p.y - y) < tol && p.x > xlo && p.x < xhi) {
            sx += p.x;
            sz += p.z;
            ++n;
        }
    if (z_out) *z_out = n ? sz / n : 0;
    return n ? sx / n : 0.5 * (xlo + xhi);
}

}  // namespace

Status read_obj_mesh(const std::string& path, const TemplateImportOptions& options, TriMesh& out) {
    // Limits (refused with a message, never allocated): the file size, vertices, triangles and
    // corners per face. A face stores its group as an index into the group names, so memory
    // stays linear in the file size (a long group name is not copied per face).
    std::error_code ec;
    const uintmax_t file_bytes = std::filesystem::file_size(path, ec);
    if (!ec && file_bytes > options.max_file_bytes)
        return Status::error(path + ": file is " + std::to_string(file_bytes) + " bytes, above the limit of " +
                             std::to_string(options.max_file_bytes));
    std::ifstream in(path);
    if (!in) return Status::error(path + ": cannot open");
    std::vector<Vec3> v;
    struct Face {
        size_t first;  // into corners
        uint32_t count, group;
    };
    std::vector<Face> faces;
    std::vector<long> corners;  // every face's vertex indices, one flat array
    std::vector<std::string> groups{""};
    std::string line;
    uint32_t group = 0;
    size_t line_no = 0, triangles = 0;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.size() < 2) continue;
        if (line[0] == 'v' && line[1] == ' ') {
            std::istringstream s(line.substr(2));
            Vec3 p;
            if (!(s >> p.x >> p.y >> p.z)) return Status::error(path + ":" + std::to_string(line_no) + ": bad vertex line");
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                return Status::error(path + ":" + std::to_string(line_no) + ": vertex coordinate is not finite");
            if (v.size() >= options.max_vertices)
                return Status::error(path + ":" + std::to_string(line_no) + ": more than " + std::to_string(options.max_vertices) + " vertices");
            v.push_back(p);
        } else if (line[0] == 'g' && line[1] == ' ') {
            std::string name = line.substr(2);
            while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
            if (name != groups[group]) {
                group = (uint32_t)groups.size();
                groups.push_back(std::move(name));
            }
        } else if (line[0] == 'f' && line[1] == ' ') {
            std::istringstream s(line.substr(2));
            Face f{corners.size(), 0, group};
            std::string tok;
            while (s >> tok) {
                const long i = std::strtol(tok.c_str(), nullptr, 10);
                if (i == 0) return Status::error(path + ":" + std::to_string(line_no) + ": bad face index '" + tok + "'");
                const long r = i > 0 ? i - 1 : long(v.size()) + i;
                if (r < 0) return Status::error(path + ":" + std::to_string(line_no) + ": face index out of range");
                corners.push_back(r);
            }
            f.count = (uint32_t)(corners.size() - f.first);
            if (f.count < 3) return Status::error(path + ":" + std::to_string(line_no) + ": face with fewer than 3 vertices");
            triangles += f.count - 2;
            if (triangles > options.max_triangles)
                return Status::error(path + ":" + std::to_string(line_no) + ": more than " + std::to_string(options.max_triangles) + " triangles");
            faces.push_back(std::move(f));
        }
    }
    bool has_body_group = false;
    for (const std::string& g : groups) has_body_group |= g == "body";
    const std::string want = !options.group.empty() ? options.group : (has_body_group ? "body" : "");
    std::vector<int64_t> remap(v.size(), -1);
    out.positions.clear();
    out.triangles.clear();
    std::vector<Triangle> tris;
    for (const Face& f : faces) {
        if (!want.empty() && groups[f.group] != want) continue;
        const long* idx = corners.data() + f.first;
        for (uint32_t k = 0; k < f.count; ++k)
            if (size_t(idx[k]) >= v.size()) return Status::error(path + ": face index " + std::to_string(idx[k] + 1) + " beyond the " + std::to_string(v.size()) + " vertices");
        for (uint32_t k = 2; k < f.count; ++k) tris.push_back({uint32_t(idx[0]), uint32_t(idx[k - 1]), uint32_t(idx[k])});
    }
    if (tris.empty()) return Status::error(path + ": no faces" + (want.empty() ? std::string() : " in group '" + want + "'"));
    // Keep the referenced vertices in file order.
    for (const Triangle& t : tris)
        for (uint32_t i : t) remap[i] = 0;
    for (size_t i = 0; i < v.size(); ++i)
        if (remap[i] == 0) {
            remap[i] = (int64_t)out.positions.size();
            out.positions.push_back(v[i]);
        }
    for (Triangle t : tris) {
        for (uint32_t& i : t) i = (uint32_t)remap[i];
        out.triangles.push_back(t);
    }
    return {};
}

Status rig_imported_mesh(TriMesh mesh, const TemplateImportOptions& options, const std::string& name, RiggedBody& out) {
    if (mesh.positions.size() < 100) return Status::error(name + ": too few vertices for a body");
    // Units and placement.
    double lo = 1e300, hi = -1e300, xs = 0;
    for (const Vec3& p : mesh.positions) {
        lo = std::min(lo, p.y);
        hi = std::max(hi, p.y);
        xs += p.x;
    }
    const double h_units = hi - lo;
    double scale = options.unit_scale;
    if (scale <= 0) {
        if (h_units > 0.5 && h_units < 3) scale = 1;          // metres
        else if (h_units >= 5 && h_units < 30) scale = 0.1;    // decimetres
        else if (h_units >= 50 && h_units < 300) scale = 0.01; // centimetres
        else if (h_units >= 500 && h_units < 3000) scale = 0.001;
        else return Status::error(name + ": height " + std::to_string(h_units) + " units: cannot tell the unit (give a unit scale)");
    }
    const double cx = xs / double(mesh.positions.size());
    for (Vec3& p : mesh.positions) p = Vec3{(p.x - cx) * scale, (p.y - lo) * scale, p.z * scale};
    // Close holes (eye sockets, mouth): centroid fans with the orientation of the surface.
    if (options.close_holes) {
        for (const auto& loop : boundary_loops(mesh)) {
            Vec3 c{0, 0, 0};
            for (const auto& e : loop) c += mesh.positions[e[0]];
            c = c / double(loop.size());
            const uint32_t ci = (uint32_t)mesh.positions.size();
            mesh.positions.push_back(c);
            for (const auto& e : loop) mesh.triangles.push_back({e[1], e[0], ci});
        }
    }
    const TopologyReport topo = check_topology(mesh.positions.size(), mesh.triangles);
    if (!topo.closed() || !topo.manifold())
        return Status::error(name + ": the template must be a closed 2-manifold mesh after hole closing (" + topo.summary() + ")");
    if (mesh_volume(mesh.positions, mesh.triangles) < 0)
        for (Triangle& t : mesh.triangles) std::swap(t[1], t[2]);  // inward faces: flip
    RiggedBody b;
    b.name = name;
    b.mesh = std::move(mesh);
    const auto& P = b.mesh.positions;
    double H = 0;
    for (const Vec3& p : P) H = std::max(H, p.y);
    BodyLandmarks& L = b.landmarks;
    L.stature = H;
    // Crotch: the lowest midline point between the legs.
    L.crotch_y = 0.48 * H;
    {
        double best = 1e300;
        for (const Vec3& p : P)
            if (std::fabs(p.x) < 0.01 * H && p.y > 0.35 * H && p.y < 0.6 * H && p.y < best) best = p.y;
        if (best < 1e300) L.crotch_y = best;
    }
    L.navel_y = 0.601 * H;
    L.rib10_y = 0.638 * H;
    L.xiphoid_y = 0.72 * H;
    L.nipple_y = 0.73 * H;
    L.sternal_notch_y = 0.818 * H;
    L.chin_y = 0.87 * H;
    auto& J = b.joints;
    // Torso centre (x = 0) and depth at a height, from the vertices inside the shoulders.
    auto torso_z = [&](double y) {
        double zlo = 1e300, zhi = -1e300;
        for (const Vec3& p : P)
            if (std::fabs(p.y - y) < 0.01 * H && std::fabs(p.x) < 0.06 * H) {
                zlo = std::min(zlo, p.z);
                zhi = std::max(zhi, p.z);
            }
        return zhi > zlo ? std::array<double, 2>{zlo, zhi} : std::array<double, 2>{-0.1, 0.1};
    };
    // Spine joints lie a third of the way from the back to the front.
    auto spine = [&](double y) {
        const auto z = torso_z(y);
        return Vec3{0, y, z[0] + 0.35 * (z[1] - z[0])};
    };
    J[J_HIPS] = spine(0.53 * H);
    J[J_SPINE] = spine(0.60 * H);
    J[J_SPINE1] = spine(0.66 * H);
    J[J_SPINE2] = spine(0.72 * H);
    J[J_CHEST] = spine(0.78 * H);
    J[J_NECK] = spine(0.845 * H);
    J[J_HEAD] = spine(0.908 * H);
    for (int side = 0; side < 2; ++side) {
        const double s = side ? -1.0 : 1.0;
        const int o = side ? J_R_CLAVICLE - J_L_CLAVICLE : 0, lo_ = side ? J_R_HIP - J_L_HIP : 0;
        // Legs from slices of the side's half.
        auto leg_at = [&](double y) {
            double z;
            const double x = side ? slice_mean(P, y, 0.01 * H, -0.2 * H, -0.005 * H, &z) : slice_mean(P, y, 0.01 * H, 0.005 * H, 0.2 * H, &z);
            return Vec3{x, y, z};
        };
        Vec3 hip = leg_at(0.44 * H);
        hip.y = 0.52 * H;
        J[J_L_HIP + lo_] = hip;
        J[J_L_KNEE + lo_] = leg_at(0.285 * H);
        Vec3 ankle = leg_at(0.05 * H);
        ankle.y = 0.039 * H;
        J[J_L_ANKLE + lo_] = ankle;
        // Foot: toe tip the frontmost low point, heel the backmost.
        Vec3 toe = ankle, heel = ankle;
        for (const Vec3& p : P)
            if (s * p.x > 0 && p.y < 0.03 * H) {
                if (p.z > toe.z) toe = p;
                if (p.z < heel.z) heel = p;
            }
        (side ? L.r_toe_tip : L.l_toe_tip) = toe;
        (side ? L.r_heel : L.l_heel) = heel;
        J[J_L_TOE + lo_] = Vec3{0.5 * (ankle.x + toe.x), 0.015 * H, ankle.z + 0.7 * (toe.z - ankle.z)};
        // Arm: the vertices well outside the torso above the crotch; principal axis through them.
        std::vector<Vec3> arm;
        for (const Vec3& p : P)
            if (s * p.x > 0.13 * H && p.y > 0.40 * H && p.y < 0.86 * H) arm.push_back(p);
        if (arm.size() < 20) return Status::error(name + ": no arm found on the " + (side ? "right" : "left") + " (the template must be in an A-pose, Y up, facing +Z)");
        // Axis from the upper part only: hands are densely meshed and often turned forward,
        // and would pull the mean and the direction towards them.
        std::vector<Vec3> upper;
        for (const Vec3& p : arm)
            if (p.y > 0.62 * H) upper.push_back(p);
        if (upper.size() < 20) upper = arm;
        Vec3 mean{0, 0, 0};
        for (const Vec3& p : upper) mean += p;
        mean = mean / double(upper.size());
        Vec3 dir{s * std::sin(0.7), -std::cos(0.7), 0};  // power iteration from a 40-degree A-pose guess
        for (int it = 0; it < 30; ++it) {
            Vec3 acc{0, 0, 0};
            for (const Vec3& p : upper) acc += (p - mean) * dot(p - mean, dir);
            dir = normalize(acc);
        }
        if (dir.y > 0) dir = -dir;  // shoulder to hand points down
        Vec3 tip = mean;
        for (const Vec3& p : arm)
            if (dot(p - mean, dir) > dot(tip - mean, dir)) tip = p;
        (side ? L.r_hand_tip : L.l_hand_tip) = tip;
        // The shoulder joint: on the arm axis at acromion height minus a joint radius.
        const double t_sh = (0.80 * H - mean.y) / dir.y;
        Vec3 shoulder = mean + dir * t_sh;
        shoulder.x = s * std::min(std::fabs(shoulder.x), 0.10 * H);
        shoulder.z = mean.z;
        // Elbow and wrist at the Winter fractions of the shoulder-to-fingertip length
        // (upper arm 0.186, forearm 0.146, hand 0.108 of H: 42% and 75% of the way).
        // Each joint is then moved to the centroid of the arm's cross-section through it, so a
        // bent or forward-turned arm keeps its joints inside.
        auto centre = [&](const Vec3& q) {
            const Vec3 ax = normalize(tip - shoulder);
            Vec3 c{0, 0, 0};
            int n = 0;
            for (const Vec3& p : arm)
                if (std::fabs(dot(p - q, ax)) < 0.012 * H && length(p - q) < 0.08 * H) {
                    c += p;
                    ++n;
                }
            return n >= 6 ? c / double(n) : q;
        };
        const Vec3 elbow = centre(lerp(shoulder, tip, 0.186 / 0.44));
        const Vec3 wrist = centre(lerp(shoulder, tip, 0.332 / 0.44));
        shoulder.z = centre(lerp(shoulder, tip, 0.08)).z;
        J[J_L_SHOULDER + o] = shoulder;
        J[J_L_ELBOW + o] = elbow;
        J[J_L_WRIST + o] = wrist;
        J[J_L_CLAVICLE + o] = Vec3{s * 0.012 * H, 0.818 * H, J[J_CHEST].z + 0.04 * H};
    }
    out = std::move(b);
    return rig_body(out);
}

Status import_template(const std::string& path, const TemplateImportOptions& options, RiggedBody& out) {
    std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
    for (char& c : ext) c = (char)std::tolower((unsigned char)c);
    const std::string base = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
    if (ext == ".obj") {
        TriMesh mesh;
        if (Status s = read_obj_mesh(path, options, mesh); !s) return s;
        return rig_imported_mesh(std::move(mesh), options, base, out);
    }
    if (ext == ".glb" || ext == "gltf") {
        TriMesh mesh;
        if (Status s = read_gltf_mesh(path, mesh); !s) return s;
        return rig_imported_mesh(std::move(mesh), options, base, out);
    }
    return Status::error(path + ": unknown template format (expected .obj, .gltf or .glb)");
}

}  // namespace pneuma::baker
