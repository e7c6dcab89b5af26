// Character import: format dispatch, validation, unit/axis normalisation and rest-pose detection.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "character_internal.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/joint_map.hpp"

namespace pneuma::baker {

using namespace detail;

std::array<double, 3> CharacterFrame::apply(const std::array<double, 3>& p) const {
    const Vec3 r = mul(rotation, p);
    return {r[0] * scale, r[1] * scale, r[2] * scale};
}
std::array<double, 3> CharacterFrame::unapply(const std::array<double, 3>& p) const {
    const Vec3 r = mul(transpose(rotation), p);
    return {r[0] / scale, r[1] / scale, r[2] / scale};
}

int Character::locate(uint32_t v, uint32_t* index_in_primitive) const {
    for (size_t p = 0; p < primitives.size(); ++p) {
        const CharacterPrimitive& cp = primitives[p];
        if (v >= cp.first_vertex && v < cp.first_vertex + cp.vertex_count) {
            if (index_in_primitive) *index_in_primitive = v - cp.first_vertex;
            return (int)p;
        }
    }
    return -1;
}

const char* rest_pose_name(RestPose p) {
    switch (p) {
        case RestPose::TPose: return "T-pose";
        case RestPose::APose: return "A-pose";
        case RestPose::Other: return "other";
        default: return "unknown";
    }
}

const char* axis_name(Axis a) {
    switch (a) {
        case Axis::PosX: return "+X";
        case Axis::NegX: return "-X";
        case Axis::PosY: return "+Y";
        case Axis::NegY: return "-Y";
        case Axis::PosZ: return "+Z";
        case Axis::NegZ: return "-Z";
        default: return "auto";
    }
}

namespace detail {

std::string file_stem(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    const size_t dot = base.find_last_of('.');
    return dot == std::string::npos || dot == 0 ? base : base.substr(0, dot);
}

Mat4 trs_matrix(const std::array<double, 3>& t, const std::array<double, 4>& q0, const std::array<double, 3>& s) {
    double qn = std::sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] + q0[3] * q0[3]);
    if (!(qn > 0)) qn = 1;
    const double x = q0[0] / qn, y = q0[1] / qn, z = q0[2] / qn, w = q0[3] / qn;
    Mat4 m = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
              2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
              2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0,
              t[0], t[1], t[2], 1};
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) m[c * 4 + r] *= s[c];
    return m;
}

Mat4 node_local_matrix(const CharacterNode& n) {
    return n.has_matrix ? n.matrix : trs_matrix(n.translation, n.rotation, n.scale);
}

void compute_normals(std::span<const float> pos, std::span<const uint32_t> indices, uint32_t first, uint32_t count,
                     std::span<float> nrm) {
    std::vector<double> acc(size_t(count) * 3, 0.0);
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        const uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        if (a < first || b < first || c < first || a >= first + count || b >= first + count || c >= first + count) continue;
        const Vec3 pa{pos[a * 3], pos[a * 3 + 1], pos[a * 3 + 2]}, pb{pos[b * 3], pos[b * 3 + 1], pos[b * 3 + 2]},
            pc{pos[c * 3], pos[c * 3 + 1], pos[c * 3 + 2]};
        const Vec3 n = cross(sub(pb, pa), sub(pc, pa));  // twice the area, area weighting
        for (uint32_t v : {a, b, c})
            for (int k = 0; k < 3; ++k) acc[size_t(v - first) * 3 + k] += n[k];
    }
    for (uint32_t i = 0; i < count; ++i) {
        Vec3 n{acc[i * 3], acc[i * 3 + 1], acc[i * 3 + 2]};
        const double len = length(n);
        n = len > 0 ? Vec3{n[0] / len, n[1] / len, n[2] / len} : Vec3{0, 1, 0};
        for (int k = 0; k < 3; ++k) nrm[size_t(first + i) * 3 + k] = (float)n[k];
    }
}

Status resolve_hierarchy(std::vector<CharacterNode>& nodes, const std::string& name) {
    for (auto& n : nodes) n.parent = -1;
    for (size_t i = 0; i < nodes.size(); ++i)
        for (int ch : nodes[i].children) {
            if (ch < 0 || (size_t)ch >= nodes.size())
                return Status::error(name + ": nodes[" + std::to_string(i) + "].children: " + std::to_string(ch) + " out of range");
            if (nodes[ch].parent >= 0 || (size_t)ch == i)
                return Status::error(name + ": nodes[" + std::to_string(ch) + "] has more than one parent (or is its own child)");
            nodes[ch].parent = (int)i;
        }
    // Every node must reach a root: a cycle has no root.
    std::vector<int> state(nodes.size(), 0);  // 0 unvisited, 1 done
    std::vector<int> stack;
    for (size_t i = 0; i < nodes.size(); ++i) {
        if (nodes[i].parent >= 0) continue;
        nodes[i].world = node_local_matrix(nodes[i]);
        state[i] = 1;
        stack.assign(nodes[i].children.begin(), nodes[i].children.end());
        while (!stack.empty()) {
            const int n = stack.back();
            stack.pop_back();
            nodes[n].world = mul(nodes[nodes[n].parent].world, node_local_matrix(nodes[n]));
            state[n] = 1;
            stack.insert(stack.end(), nodes[n].children.begin(), nodes[n].children.end());
        }
    }
    for (size_t i = 0; i < nodes.size(); ++i)
        if (!state[i]) return Status::error(name + ": nodes[" + std::to_string(i) + "] is part of a cycle in the node hierarchy");
    for (size_t i = 0; i < nodes.size(); ++i)
        for (double v : nodes[i].world)
            if (!std::isfinite(v)) return Status::error(name + ": nodes[" + std::to_string(i) + "]: world transform is not finite");
    return {};
}

}  // namespace detail

namespace {

Vec3 axis_vector(Axis a) {
    switch (a) {
        case Axis::PosX: return {1, 0, 0};
        case Axis::NegX: return {-1, 0, 0};
        case Axis::NegY: return {0, -1, 0};
        case Axis::PosZ: return {0, 0, 1};
        case Axis::NegZ: return {0, 0, -1};
        default: return {0, 1, 0};
    }
}

Axis snap_axis(const Vec3& v) {
    int best = 0;
    for (int k = 1; k < 3; ++k)
        if (std::fabs(v[k]) > std::fabs(v[best])) best = k;
    const bool neg = v[best] < 0;
    return best == 0 ? (neg ? Axis::NegX : Axis::PosX) : best == 1 ? (neg ? Axis::NegY : Axis::PosY) : (neg ? Axis::NegZ : Axis::PosZ);
}

void bounds(const std::vector<float>& p, Vec3& lo, Vec3& hi) {
    lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
    for (size_t i = 0; i + 2 < p.size(); i += 3)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], (double)p[i + k]), hi[k] = std::max(hi[k], (double)p[i + k]);
}

// Arm angle below the horizontal from the mesh alone: the outermost vertices on each side are
// taken as the hands, the shoulders as the anthropometric average (acromion at 81.8% of the
// height, half the biacromial breadth 11.5% of the height from the midline; ANSUR II means).
float mesh_arm_angle(const Character& c) {
    Vec3 lo, hi;
    bounds(c.positions, lo, hi);
    const double H = hi[1] - lo[1];
    if (!(H > 0)) return 0.f;
    const double xc = 0.5 * (lo[0] + hi[0]), sy = lo[1] + 0.818 * H, sx = 0.115 * H;
    size_t il = 0, ir = 0;
    for (size_t i = 0; i < c.vertex_count(); ++i) {
        if (c.positions[i * 3] > c.positions[il * 3]) il = i;
        if (c.positions[i * 3] < c.positions[ir * 3]) ir = i;
    }
    auto angle = [&](size_t v, double side) {
        const double dx = std::max(1e-9, side * (c.positions[v * 3] - xc) - sx);
        return std::atan2(sy - c.positions[v * 3 + 1], dx) * 180.0 / M_PI;
    };
    return (float)(0.5 * (angle(il, 1) + angle(ir, -1)));
}

RestPose classify_arm_angle(float deg) {
    if (deg < 20.f) return RestPose::TPose;
    if (deg <= 65.f) return RestPose::APose;
    return RestPose::Other;
}

}  // namespace

Status validate_character(const Character& c) {
    const std::string& nm = c.source;
    const size_t n = c.positions.size() / 3;
    if (n == 0) return Status::error(nm + ": no vertices");
    if (c.positions.size() != n * 3 || c.normals.size() != n * 3 || c.texcoords.size() != n * 2 || c.joints.size() != n * 4 ||
        c.weights.size() != n * 4 || c.source_positions.size() != n * 3 || c.source_normals.size() != n * 3 ||
        c.to_normalised.size() != n * 9)
        return Status::error(nm + ": per-vertex arrays disagree in size (internal error)");
    if (c.indices.empty() || c.indices.size() % 3) return Status::error(nm + ": no triangles");
    for (size_t i = 0; i < c.indices.size(); ++i)
        if (c.indices[i] >= n)
            return Status::error(nm + ": triangle corner " + std::to_string(i) + " uses vertex " + std::to_string(c.indices[i]) +
                                 " of " + std::to_string(n));
    for (size_t i = 0; i < c.positions.size(); ++i)
        if (!std::isfinite(c.positions[i]))
            return Status::error(nm + ": vertex " + std::to_string(i / 3) + " position is not finite");
    uint32_t expect_v = 0, expect_i = 0;
    for (const CharacterPrimitive& p : c.primitives) {
        if (p.first_vertex != expect_v || p.first_index != expect_i)
            return Status::error(nm + ": primitive '" + p.name + "' is not contiguous (internal error)");
        for (uint32_t k = 0; k < p.index_count; ++k) {
            const uint32_t v = c.indices[p.first_index + k];
            if (v < p.first_vertex || v >= p.first_vertex + p.vertex_count)
                return Status::error(nm + ": primitive '" + p.name + "' triangle uses a vertex of another primitive");
        }
        expect_v += p.vertex_count, expect_i += p.index_count;
    }
    if (expect_v != n || expect_i != c.indices.size()) return Status::error(nm + ": primitives do not cover the mesh (internal error)");
    Vec3 lo, hi;
    bounds(c.positions, lo, hi);
    const double diag = length(sub(hi, lo));
    if (!(diag > 0)) return Status::error(nm + ": degenerate mesh: every vertex is at the same point");
    size_t good = 0;
    const double eps = 1e-12 * diag * diag;
    for (size_t t = 0; t < c.indices.size(); t += 3) {
        const float* a = &c.positions[c.indices[t] * 3];
        const float* b = &c.positions[c.indices[t + 1] * 3];
        const float* d = &c.positions[c.indices[t + 2] * 3];
        const Vec3 e1{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        if (length(cross(e1, e2)) > eps) ++good;
    }
    if (good == 0) return Status::error(nm + ": degenerate mesh: all " + std::to_string(c.indices.size() / 3) + " triangles have zero area");
    return {};
}

Status normalise_character(Character& c, const ImportOptions& options) {
    const std::string& nm = c.source;
    Vec3 lo, hi;
    bounds(c.positions, lo, hi);
    CharacterFrame f;

    // Axes.
    Axis up = options.up, fwd = options.forward;
    std::string reason;
    if (up == Axis::Auto || fwd == Axis::Auto) {
        JointMapping jm;
        UserJointMap user;
        const UserJointMap* up_map = nullptr;
        if (!options.joint_map_path.empty()) {
            if (Status s = load_user_joint_map(options.joint_map_path, user); !s) return s;
            up_map = &user;
        }
        c.frame = CharacterFrame{};  // identity while the joints are read in the file frame
        const bool mapped = !c.skins.empty() && (bool)map_joints(c, up_map, jm);
        auto pos = [&](CanonicalJoint j) { return node_position(c, jm.node[(int)j]); };
        if (mapped) {
            const Vec3 u = sub(pos(CanonicalJoint::head), pos(CanonicalJoint::hips));
            Vec3 l = sub(pos(CanonicalJoint::shoulder_l), pos(CanonicalJoint::shoulder_r));
            if (length(l) < 1e-9) l = sub(pos(CanonicalJoint::hip_l), pos(CanonicalJoint::hip_r));
            const Axis su = snap_axis(u), sl = snap_axis(l);
            const Vec3 uv = axis_vector(su), lv = axis_vector(sl);
            if (length(u) > 0 && length(l) > 0 && std::fabs(dot(uv, lv)) < 0.5) {
                if (up == Axis::Auto) up = su;
                if (fwd == Axis::Auto) fwd = snap_axis(cross(lv, uv));  // left x up = forward
                reason = "from the skeleton (" + jm.convention + " names): hips->head and right->left shoulder";
            }
        }
        if (reason.empty()) {
            const ShapeOrientation so = shape_orientation(c.positions, up, fwd);
            up = so.up, fwd = so.forward, reason = so.reason;
        }
    } else {
        reason = "given as options";
    }
    const Vec3 uv = axis_vector(up), fv = axis_vector(fwd);
    if (std::fabs(dot(uv, fv)) > 0.5)
        return Status::error(nm + ": up axis " + axis_name(up) + " and forward axis " + axis_name(fwd) + " are not perpendicular");
    const Vec3 lv = cross(uv, fv);  // the character's left, +X after normalisation
    for (int col = 0; col < 3; ++col) {
        f.rotation[col * 3 + 0] = lv[col];
        f.rotation[col * 3 + 1] = uv[col];
        f.rotation[col * 3 + 2] = fv[col];
    }
    f.file_up = up, f.file_forward = fwd;
    f.axes_reason = reason;

    // Units: the height along the up axis.
    double h = 0;
    for (int k = 0; k < 3; ++k)
        if (uv[k] != 0) h = hi[k] - lo[k];
    if (options.unit_scale > 0) {
        f.scale = options.unit_scale;
        f.scale_reason = "given as an option";
    } else if (h >= 0.3 && h <= 3.0) {
        f.scale = 1.0;
        f.scale_reason = "metres (height " + std::to_string(h) + " units is a plausible human height)";
    } else if (h > 0) {
        const double cands[] = {0.01, 0.1, 0.0254, 0.001};
        const char* names[] = {"centimetres", "decimetres", "inches", "millimetres"};
        int best = -1;
        double best_err = 1e300;
        for (int i = 0; i < 4; ++i) {
            const double err = std::fabs(std::log(h * cands[i] / 1.7));
            if (err < best_err) best_err = err, best = i;
        }
        f.scale = cands[best];
        f.scale_reason = std::string(names[best]) + " (height " + std::to_string(h) +
                         " units; this factor gives the height closest to 1.7 m)";
        c.warnings.push_back(nm + ": units taken as " + names[best] + "; pass a unit scale to override");
    }

    // Apply.
    Mat3 A = f.rotation;
    for (double& v : A) v *= f.scale;
    const size_t n = c.vertex_count();
    for (size_t i = 0; i < n; ++i) {
        const Vec3 p{c.positions[i * 3], c.positions[i * 3 + 1], c.positions[i * 3 + 2]};
        const Vec3 q = mul(A, p);
        const Vec3 nn = mul(f.rotation, Vec3{c.normals[i * 3], c.normals[i * 3 + 1], c.normals[i * 3 + 2]});
        Mat3 L;
        for (int k = 0; k < 9; ++k) L[k] = c.to_normalised[i * 9 + k];
        const Mat3 AL = mul(A, L);
        for (int k = 0; k < 3; ++k) c.positions[i * 3 + k] = (float)q[k], c.normals[i * 3 + k] = (float)nn[k];
        for (int k = 0; k < 9; ++k) c.to_normalised[i * 9 + k] = (float)AL[k];
    }
    c.frame = f;
    bounds(c.positions, lo, hi);
    c.height_m = (float)(hi[1] - lo[1]);

    // Rest pose.
    JointMapping jm;
    UserJointMap user;
    if (!options.joint_map_path.empty()) load_user_joint_map(options.joint_map_path, user);
    if (!c.skins.empty() && map_joints(c, options.joint_map_path.empty() ? nullptr : &user, jm)) {
        double sum = 0;
        for (auto [s, e] : {std::pair{CanonicalJoint::shoulder_l, CanonicalJoint::elbow_l},
                            std::pair{CanonicalJoint::shoulder_r, CanonicalJoint::elbow_r}}) {
            const Vec3 d = sub(node_position(c, jm.node[(int)e]), node_position(c, jm.node[(int)s]));
            sum += std::atan2(-d[1], std::hypot(d[0], d[2])) * 180.0 / M_PI;
        }
        c.arm_angle_deg = (float)(sum / 2);
        c.arm_angle_method = "joints";
    } else {
        c.arm_angle_deg = mesh_arm_angle(c);
        c.arm_angle_method = "mesh";
    }
    c.rest_pose = classify_arm_angle(c.arm_angle_deg);
    return {};
}

Status import_character_from_memory(std::span<const uint8_t> bytes, const std::string& name, const std::string& base_dir,
                                    const ImportOptions& options, Character& out) {
    Character c;
    c.source = name;
    if (bytes.size() > options.max_file_bytes)
        return Status::error(name + ": " + std::to_string(bytes.size()) + " bytes, above the limit of " +
                             std::to_string(options.max_file_bytes));
    std::string ext;
    if (const size_t dot = name.find_last_of('.'); dot != std::string::npos) {
        ext = name.substr(dot + 1);
        for (char& ch : ext) ch = (char)std::tolower((unsigned char)ch);
    }
    Status s;
    try {
        if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
            c.format = CharacterFormat::Glb;
            s = import_gltf(bytes, name, base_dir, true, options, c);
        } else if (ext == "gltf" || (ext != "obj" && !bytes.empty() && bytes[0] == '{')) {
            c.format = CharacterFormat::Gltf;
            s = import_gltf(bytes, name, base_dir, false, options, c);
        } else if (ext == "obj") {
            c.format = CharacterFormat::Obj;
            s = import_obj(bytes, name, options, c);
        } else if (ext == "glb") {
            return Status::error(name + ": not a GLB file (no 'glTF' magic)");
        } else {
            return Status::error(name + ": unknown character format (expected .gltf, .glb or .obj)");
        }
    } catch (const std::bad_alloc&) {
        return Status::error(name + ": out of memory while importing");
    }
    if (!s) return s;
    if (Status v = validate_character(c); !v) return v;
    if (Status v = normalise_character(c, options); !v) return v;
    out = std::move(c);
    return {};
}

Status import_character(const std::string& path, const ImportOptions& options, Character& out) {
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes, options.max_file_bytes); !s) return s;
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash == 0 ? 1 : slash);
    return import_character_from_memory(bytes.span(), path, dir, options, out);
}

}  // namespace pneuma::baker
