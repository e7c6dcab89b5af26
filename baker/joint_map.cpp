// Joint naming conventions -> canonical humanoid joints, user mapping files, humanoid check.
#include "pneuma/baker/joint_map.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "character_internal.hpp"
#include "pneuma/baker/io.hpp"

namespace pneuma::baker {

using namespace detail;
using CJ = CanonicalJoint;

namespace {

const char* const kNames[kCanonicalJointCount] = {
    "hips", "spine", "spine1", "spine2", "chest", "neck", "head", "clavicle_l", "clavicle_r", "shoulder_l", "shoulder_r",
    "elbow_l", "elbow_r", "wrist_l", "wrist_r", "hip_l", "hip_r", "knee_l", "knee_r", "ankle_l", "ankle_r"};

struct Entry {
    const char* name;
    CJ joint;
};

// Names as the conventions spell them (normalised before matching).
const Entry kPneuma[] = {
    {"hips", CJ::hips}, {"spine", CJ::spine}, {"spine1", CJ::spine1}, {"spine2", CJ::spine2}, {"chest", CJ::chest},
    {"neck", CJ::neck}, {"head", CJ::head}, {"clavicle_l", CJ::clavicle_l}, {"clavicle_r", CJ::clavicle_r},
    {"shoulder_l", CJ::shoulder_l}, {"shoulder_r", CJ::shoulder_r}, {"elbow_l", CJ::elbow_l}, {"elbow_r", CJ::elbow_r},
    {"wrist_l", CJ::wrist_l}, {"wrist_r", CJ::wrist_r}, {"hip_l", CJ::hip_l}, {"hip_r", CJ::hip_r},
    {"knee_l", CJ::knee_l}, {"knee_r", CJ::knee_r}, {"ankle_l", CJ::ankle_l}, {"ankle_r", CJ::ankle_r}};
const Entry kMixamo[] = {
    {"Hips", CJ::hips}, {"Spine", CJ::spine}, {"Spine1", CJ::spine1}, {"Spine2", CJ::spine2}, {"Neck", CJ::neck},
    {"Head", CJ::head}, {"LeftShoulder", CJ::clavicle_l}, {"RightShoulder", CJ::clavicle_r}, {"LeftArm", CJ::shoulder_l},
    {"RightArm", CJ::shoulder_r}, {"LeftForeArm", CJ::elbow_l}, {"RightForeArm", CJ::elbow_r}, {"LeftHand", CJ::wrist_l},
    {"RightHand", CJ::wrist_r}, {"LeftUpLeg", CJ::hip_l}, {"RightUpLeg", CJ::hip_r}, {"LeftLeg", CJ::knee_l},
    {"RightLeg", CJ::knee_r}, {"LeftFoot", CJ::ankle_l}, {"RightFoot", CJ::ankle_r}};
// UE4 mannequin; UE5 Manny adds spine_04/spine_05 (spine_05 carries neck and clavicles).
const Entry kUnreal[] = {
    {"pelvis", CJ::hips}, {"spine_01", CJ::spine}, {"spine_02", CJ::spine1}, {"spine_03", CJ::spine2},
    {"spine_05", CJ::chest}, {"neck_01", CJ::neck}, {"head", CJ::head}, {"clavicle_l", CJ::clavicle_l},
    {"clavicle_r", CJ::clavicle_r}, {"upperarm_l", CJ::shoulder_l}, {"upperarm_r", CJ::shoulder_r},
    {"lowerarm_l", CJ::elbow_l}, {"lowerarm_r", CJ::elbow_r}, {"hand_l", CJ::wrist_l}, {"hand_r", CJ::wrist_r},
    {"thigh_l", CJ::hip_l}, {"thigh_r", CJ::hip_r}, {"calf_l", CJ::knee_l}, {"calf_r", CJ::knee_r},
    {"foot_l", CJ::ankle_l}, {"foot_r", CJ::ankle_r}};
// VRM humanoid bone names (VRM 0.x and 1.0). VRM's chest sits below upperChest.
const Entry kVrm[] = {
    {"hips", CJ::hips}, {"spine", CJ::spine}, {"chest", CJ::spine1}, {"upperChest", CJ::chest}, {"neck", CJ::neck},
    {"head", CJ::head}, {"leftShoulder", CJ::clavicle_l}, {"rightShoulder", CJ::clavicle_r},
    {"leftUpperArm", CJ::shoulder_l}, {"rightUpperArm", CJ::shoulder_r}, {"leftLowerArm", CJ::elbow_l},
    {"rightLowerArm", CJ::elbow_r}, {"leftHand", CJ::wrist_l}, {"rightHand", CJ::wrist_r},
    {"leftUpperLeg", CJ::hip_l}, {"rightUpperLeg", CJ::hip_r}, {"leftLowerLeg", CJ::knee_l},
    {"rightLowerLeg", CJ::knee_r}, {"leftFoot", CJ::ankle_l}, {"rightFoot", CJ::ankle_r}};
// VRoid Studio's node names for the same bones.
const Entry kVroid[] = {
    {"J_Bip_C_Hips", CJ::hips}, {"J_Bip_C_Spine", CJ::spine}, {"J_Bip_C_Chest", CJ::spine1},
    {"J_Bip_C_UpperChest", CJ::chest}, {"J_Bip_C_Neck", CJ::neck}, {"J_Bip_C_Head", CJ::head},
    {"J_Bip_L_Shoulder", CJ::clavicle_l}, {"J_Bip_R_Shoulder", CJ::clavicle_r}, {"J_Bip_L_UpperArm", CJ::shoulder_l},
    {"J_Bip_R_UpperArm", CJ::shoulder_r}, {"J_Bip_L_LowerArm", CJ::elbow_l}, {"J_Bip_R_LowerArm", CJ::elbow_r},
    {"J_Bip_L_Hand", CJ::wrist_l}, {"J_Bip_R_Hand", CJ::wrist_r}, {"J_Bip_L_UpperLeg", CJ::hip_l},
    {"J_Bip_R_UpperLeg", CJ::hip_r}, {"J_Bip_L_LowerLeg", CJ::knee_l}, {"J_Bip_R_LowerLeg", CJ::knee_r},
    {"J_Bip_L_Foot", CJ::ankle_l}, {"J_Bip_R_Foot", CJ::ankle_r}};

struct Convention {
    const char* name;
    const Entry* entries;
    size_t count;
};
const Convention kConventions[] = {
    {"pneuma", kPneuma, std::size(kPneuma)}, {"mixamo", kMixamo, std::size(kMixamo)},
    {"unreal", kUnreal, std::size(kUnreal)}, {"vrm", kVrm, std::size(kVrm)}, {"vroid", kVroid, std::size(kVroid)}};

std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
    return s;
}

}  // namespace

const char* canonical_joint_name(CanonicalJoint j) { return (uint32_t)j < kCanonicalJointCount ? kNames[(int)j] : nullptr; }

bool canonical_joint_from_name(const std::string& name, CanonicalJoint* out) {
    for (uint32_t i = 0; i < kCanonicalJointCount; ++i)
        if (name == kNames[i]) {
            if (out) *out = (CanonicalJoint)i;
            return true;
        }
    return false;
}

bool canonical_joint_required(CanonicalJoint j) {
    return !(j == CJ::spine1 || j == CJ::spine2 || j == CJ::chest || j == CJ::clavicle_l || j == CJ::clavicle_r);
}

std::string normalise_joint_name(const std::string& name) {
    size_t start = name.find_last_of(":|");
    start = start == std::string::npos ? 0 : start + 1;
    std::string s;
    for (size_t i = start; i < name.size(); ++i) {
        const char c = name[i];
        if (c == '_' || c == '.' || c == '-' || c == ' ') continue;
        s.push_back((char)std::tolower((unsigned char)c));
    }
    return s;
}

Status parse_user_joint_map(const std::string& text, const std::string& name, UserJointMap& out) {
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded()) return Status::error(name + ": joint map is not valid JSON");
    if (j.is_object() && j.contains("joints")) j = j["joints"];
    if (!j.is_object()) return Status::error(name + ": joint map must be a JSON object {\"hips\": \"<node name>\", ...}");
    UserJointMap m;
    for (auto& [k, v] : j.items()) {
        if (!canonical_joint_from_name(k, nullptr))
            return Status::error(name + ": joint map key '" + k + "' is not a canonical joint (hips, spine, spine1, spine2, "
                                 "chest, neck, head, clavicle_l/r, shoulder_l/r, elbow_l/r, wrist_l/r, hip_l/r, knee_l/r, ankle_l/r)");
        if (!v.is_string() || v.get<std::string>().empty())
            return Status::error(name + ": joint map key '" + k + "': value must be a node name (string)");
        m.entries.emplace_back(k, v.get<std::string>());
    }
    out = std::move(m);
    return {};
}

Status load_user_joint_map(const std::string& path, UserJointMap& out) {
    AlignedBytes b;
    if (Status s = read_file(path, b, uint64_t(1) << 24); !s) return s;
    return parse_user_joint_map(std::string((const char*)b.data(), b.size()), path, out);
}

std::array<double, 3> node_position(const Character& c, int node) {
    if (node < 0 || (size_t)node >= c.nodes.size()) return {0, 0, 0};
    const auto& w = c.nodes[node].world;
    return c.frame.apply({w[12], w[13], w[14]});
}

Status map_joints(const Character& c, const UserJointMap* user, JointMapping& out) {
    out = JointMapping{};
    const std::string& nm = c.source;
    // Candidate nodes: the joints of every skin.
    std::vector<int> cand;
    for (const CharacterSkin& s : c.skins) cand.insert(cand.end(), s.joints.begin(), s.joints.end());
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    size_t unnamed = 0;
    for (int n : cand)
        if (c.nodes[n].name.empty()) ++unnamed;

    std::array<int, kCanonicalJointCount> best;
    best.fill(-1);
    int best_score = 0;
    if (!c.vrm_bones.empty()) {
        for (const auto& [bone, node] : c.vrm_bones)
            for (const Entry& e : kVrm)
                if (bone == e.name) best[(int)e.joint] = node;
        out.convention = "vrm-extension";
        best_score = 1;
    } else {
        std::map<std::string, int> by_name;
        for (int n : cand)
            if (!c.nodes[n].name.empty()) by_name.emplace(normalise_joint_name(c.nodes[n].name), n);
        for (const Convention& conv : kConventions) {
            std::array<int, kCanonicalJointCount> m;
            m.fill(-1);
            int score = 0;
            for (size_t i = 0; i < conv.count; ++i) {
                auto it = by_name.find(normalise_joint_name(conv.entries[i].name));
                if (it != by_name.end() && m[(int)conv.entries[i].joint] < 0) m[(int)conv.entries[i].joint] = it->second, ++score;
            }
            if (score > best_score) best_score = score, best = m, out.convention = conv.name;
        }
    }
    if (best_score == 0) out.convention = "none";
    out.node = best;
    if (user) {
        for (const auto& [canon, node_name] : user->entries) {
            CanonicalJoint j;
            canonical_joint_from_name(canon, &j);
            int found = -1;
            for (size_t n = 0; n < c.nodes.size() && found < 0; ++n)
                if (c.nodes[n].name == node_name) found = (int)n;
            if (found < 0)
                return Status::error(nm + ": joint map entry '" + canon + "' -> '" + node_name + "': no node has that name");
            out.node[(int)j] = found;
            out.notes.push_back(canon + " = '" + node_name + "' (user mapping)");
        }
        if (!user->entries.empty()) out.convention = out.convention == "none" ? "user" : out.convention + "+user";
    }
    // Names (and a user mapping) that leave required joints unmapped: the joint tree itself
    // (unnamed or numbered joints); what was mapped by name is kept.
    bool named_complete = true;
    for (uint32_t i = 0; i < kCanonicalJointCount; ++i) named_complete &= !canonical_joint_required((CJ)i) || out.node[i] >= 0;
    if (!named_complete && !cand.empty()) {
        std::array<int, kCanonicalJointCount> st;
        std::string why;
        if (detail::map_joints_by_structure(c, cand, st, why)) {
            for (uint32_t i = 0; i < kCanonicalJointCount; ++i)
                if (out.node[i] < 0) out.node[i] = st[i];
            out.convention = out.convention == "none" ? "structure" : out.convention + "+structure";
            out.notes.push_back(why);
        } else {
            out.notes.push_back("the joint tree gives no humanoid either: " + why);
        }
    }
    // chest: the spine joint the neck hangs from, when no name said which.
    if (out.node[(int)CJ::chest] < 0 && out.node[(int)CJ::neck] >= 0) {
        const int p = c.nodes[out.node[(int)CJ::neck]].parent;
        if (p >= 0) {
            out.node[(int)CJ::chest] = p;
            out.notes.push_back("chest = '" + c.nodes[p].name + "' (parent of neck)");
        }
    }
    for (uint32_t i = 0; i < kCanonicalJointCount; ++i)
        if (out.node[i] < 0) (canonical_joint_required((CJ)i) ? out.missing_required : out.missing_optional).push_back(kNames[i]);
    out.complete = out.missing_required.empty();
    out.fallback = out.complete ? AlignmentMethod::Skeleton : AlignmentMethod::ShapeBased;

    std::string skins;
    for (size_t i = 0; i < c.skins.size(); ++i) skins += (i ? ", '" : "'") + c.skins[i].name + "'";
    if (c.skins.empty()) {
        out.report = nm + ": no skin, so no skeleton to align to; alignment falls back to shape-based";
        return Status::error(out.report);
    }
    if (out.complete) {
        out.report = nm + ": skin " + skins + ": " + std::to_string(cand.size()) + " joints mapped with the " + out.convention +
                     " convention; alignment uses the skeleton";
        if (!out.missing_optional.empty()) out.report += " (optional joints not found: " + join(out.missing_optional) + ")";
        return {};
    }
    out.report = nm + ": skin " + skins + " has " + std::to_string(cand.size()) + " joints";
    if (unnamed) out.report += ", " + std::to_string(unnamed) + " of them unnamed";
    out.report += best_score == 0 ? "; no known naming convention (Mixamo, Unreal, VRM, VRoid, Pneuma) matches"
                                  : "; best convention " + out.convention;
    out.report += "; missing canonical joints: " + join(out.missing_required) +
                  ". Alignment falls back to shape-based (give a joint mapping file to use the skeleton)";
    return Status::error(out.report);
}

namespace {

// Number of separate intervals that the mesh's cross-section at height y covers along axis
// `ax` (0 = X, 2 = Z), ignoring intervals narrower than `min_width`.
int section_intervals(const Character& c, double y, int ax, double merge_gap, double min_width) {
    std::vector<std::pair<double, double>> iv;
    for (size_t t = 0; t + 2 < c.indices.size(); t += 3) {
        const float* p[3] = {&c.positions[c.indices[t] * 3], &c.positions[c.indices[t + 1] * 3], &c.positions[c.indices[t + 2] * 3]};
        double lo = 1e300, hi = -1e300;
        int hits = 0;
        for (int e = 0; e < 3; ++e) {
            const float* a = p[e];
            const float* b = p[(e + 1) % 3];
            if ((a[1] - y) * (b[1] - y) > 0 || a[1] == b[1]) continue;
            const double u = (y - a[1]) / (b[1] - a[1]);
            const double x = a[ax] + u * (b[ax] - a[ax]);
            lo = std::min(lo, x), hi = std::max(hi, x), ++hits;
        }
        if (hits >= 2) iv.emplace_back(lo, hi);
    }
    std::sort(iv.begin(), iv.end());
    int count = 0;
    double cur_lo = 0, cur_hi = -1e300;
    bool open = false;
    for (auto [lo, hi] : iv) {
        if (open && lo <= cur_hi + merge_gap) {
            cur_hi = std::max(cur_hi, hi);
            continue;
        }
        if (open && cur_hi - cur_lo >= min_width) ++count;
        cur_lo = lo, cur_hi = hi, open = true;
    }
    if (open && cur_hi - cur_lo >= min_width) ++count;
    return count;
}

}  // namespace

Status check_humanoid(const Character& c, const JointMapping* mapping, HumanoidReport& out) {
    out = HumanoidReport{};
    const std::string& nm = c.source;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (size_t i = 0; i < c.positions.size(); i += 3)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], (double)c.positions[i + k]), hi[k] = std::max(hi[k], (double)c.positions[i + k]);
    const double H = hi[1] - lo[1], W = hi[0] - lo[0], D = hi[2] - lo[2];
    out.height_m = (float)H;
    if (mapping && mapping->complete) {
        out.method = "joints";
        auto y = [&](CJ j) { return node_position(c, mapping->node[(int)j])[1]; };
        auto x = [&](CJ j) { return node_position(c, mapping->node[(int)j])[0]; };
        struct Order {
            CJ above, below;
        };
        const Order chain[] = {{CJ::head, CJ::neck}, {CJ::neck, CJ::hips}, {CJ::hips, CJ::knee_l}, {CJ::hips, CJ::knee_r},
                               {CJ::knee_l, CJ::ankle_l}, {CJ::knee_r, CJ::ankle_r}};
        for (const Order& o : chain)
            if (!(y(o.above) > y(o.below))) {
                out.reason = std::string(kNames[(int)o.above]) + " is not above " + kNames[(int)o.below] + " in the normalised frame";
                return Status::error(nm + ": not a standing humanoid: " + out.reason);
            }
        if (!(x(CJ::shoulder_l) > x(CJ::shoulder_r)) || !(x(CJ::hip_l) > x(CJ::hip_r))) {
            out.reason = "left joints are not on the character's left (+X)";
            return Status::error(nm + ": not a standing humanoid: " + out.reason);
        }
        out.humanoid = true;
        out.reason = "skeleton (" + mapping->convention + ") is upright with left and right limbs";
        return {};
    }
    out.method = "shape";
    if (!(H > 0)) {
        out.reason = "zero height";
        return Status::error(nm + ": not a humanoid: " + out.reason);
    }
    if (!(H >= 1.5 * D)) {
        char b[400];
        std::snprintf(b, sizeof b,
                      "height %.3f m (along the file's %s, %s) is less than 1.5 x its depth %.3f m (width %.3f m)", H, axis_name(c.frame.file_up),
                      c.frame.axes_reason.empty() ? "the up axis" : c.frame.axes_reason.c_str(), D, W);
        out.reason = b;
        return Status::error(nm + ": not a standing humanoid: " + out.reason + "; if it is one lying or turned, give its axes with --up and --forward");
    }
    for (double f : {0.10, 0.20, 0.30}) {
        const double y = lo[1] + f * H;
        const int nx = section_intervals(c, y, 0, 0.002 * H, 0.02 * H);
        const int nz = section_intervals(c, y, 2, 0.002 * H, 0.02 * H);
        if (nx == 2 || nz == 2) ++out.leg_sections;
    }
    if (out.leg_sections < 2) {
        out.reason = "no two separate legs: only " + std::to_string(out.leg_sections) +
                     " of the cross sections at 10, 20 and 30% of the height cut exactly two parts (width " +
                     std::to_string(W) + " m, depth " + std::to_string(D) + " m, height " + std::to_string(H) + " m)";
        return Status::error(nm + ": not a humanoid by shape: " + out.reason +
                             "; give a skinned character with named joints or a joint mapping file if it is one");
    }
    out.humanoid = true;
    out.reason = "upright (height " + std::to_string(H) + " m >= 1.5 x depth) with two legs in " +
                 std::to_string(out.leg_sections) + " of 3 cross sections";
    return {};
}

}  // namespace pneuma::baker
