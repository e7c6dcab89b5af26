// The humanoid joints of a skeleton whose names say nothing (glTF samples, exports with
// numbered or stripped bones), read off the joint tree and the joint positions
// (character_internal.hpp, map_joints_by_structure):
//  - the hips are the joint with two mirrored child subtrees (the legs: equal joint count and
//    depth) whose third subtree holds a second joint with a mirrored pair (the chest, with the
//    arms); the chest's remaining subtree is the neck and head;
//  - along each leg: hip, knee, ankle; along each arm: (clavicle,) shoulder, elbow, wrist,
//    following the larger child where a hand branches into fingers;
//  - the spine is the path from the hips to the chest;
//  - left and right: up is hips -> head, forward is ankle -> toe where the legs have a toe joint,
//    else the mesh's toes (shape_orientation); the left limbs lie on the side of up x forward.
#include <algorithm>
#include <cmath>
#include <functional>
#include <glm/glm.hpp>

#include "character_internal.hpp"
#include "pneuma/baker/joint_map.hpp"

namespace pneuma::baker::detail {

namespace {

using CJ = CanonicalJoint;

struct Tree {
    std::vector<int> joints;                // node indices
    std::vector<int> parent;                // per node: nearest ancestor that is a joint, -1
    std::vector<std::vector<int>> children; // per node
    std::vector<int> size, depth;           // per node: joints in its subtree, longest path
};

Tree joint_tree(const Character& c, const std::vector<int>& joints) {
    Tree t;
    t.joints = joints;
    const size_t n = c.nodes.size();
    std::vector<uint8_t> is_joint(n, 0);
    for (int j : joints) is_joint[j] = 1;
    t.parent.assign(n, -1), t.children.assign(n, {}), t.size.assign(n, 0), t.depth.assign(n, 0);
    for (int j : joints) {
        int p = c.nodes[j].parent;
        for (int guard = 0; p >= 0 && !is_joint[p] && guard < 100000; ++guard) p = c.nodes[p].parent;
        t.parent[j] = p;
        if (p >= 0) t.children[p].push_back(j);
    }
    std::function<void(int)> visit = [&](int j) {
        t.size[j] = 1, t.depth[j] = 1;
        for (int ch : t.children[j]) {
            visit(ch);
            t.size[j] += t.size[ch], t.depth[j] = std::max(t.depth[j], 1 + t.depth[ch]);
        }
    };
    for (int j : joints)
        if (t.parent[j] < 0) visit(j);
    return t;
}

// Two children of j with mirrored subtrees (same joint count and depth, at least 2 joints),
// the remaining children in `rest`.
bool mirrored_pair(const Tree& t, int j, int& a, int& b, std::vector<int>& rest) {
    const auto& ch = t.children[j];
    for (size_t x = 0; x < ch.size(); ++x)
        for (size_t y = x + 1; y < ch.size(); ++y) {
            if (t.size[ch[x]] != t.size[ch[y]] || t.depth[ch[x]] != t.depth[ch[y]] || t.depth[ch[x]] < 2) continue;
            a = ch[x], b = ch[y], rest.clear();
            for (int c : ch)
                if (c != a && c != b) rest.push_back(c);
            if (!rest.empty()) return true;
        }
    return false;
}

bool in_subtree(const Tree& t, int root, int j) {
    for (int p = j; p >= 0; p = t.parent[p])
        if (p == root) return true;
    return false;
}

// The chain from j down, following the child with the largest subtree (fingers branch off a hand).
std::vector<int> chain(const Tree& t, int j) {
    std::vector<int> out;
    while (j >= 0) {
        out.push_back(j);
        int best = -1;
        for (int c : t.children[j])
            if (best < 0 || t.size[c] > t.size[best]) best = c;
        j = best;
    }
    return out;
}

glm::dvec3 pos(const Character& c, int node) {
    const auto& w = c.nodes[node].world;
    return glm::dvec3(w[12], w[13], w[14]);
}

// Where a limb's two long bones start (thigh and shin, upper arm and forearm): the pair of
// consecutive segments whose shorter one is longest. Joints before it are a clavicle; after the
// third, a toe or fingers.
size_t long_bones(const Character& c, const std::vector<int>& ch) {
    size_t best = 0;
    double best_len = -1;
    for (size_t i = 0; i + 2 < ch.size(); ++i) {
        const double a = glm::length(pos(c, ch[i + 1]) - pos(c, ch[i])), b = glm::length(pos(c, ch[i + 2]) - pos(c, ch[i + 1]));
        if (std::min(a, b) > best_len) best_len = std::min(a, b), best = i;
    }
    return best;
}

}  // namespace

bool map_joints_by_structure(const Character& c, const std::vector<int>& joints, std::array<int, kCanonicalJointCount>& m, std::string& why) {
    m.fill(-1);
    const Tree t = joint_tree(c, joints);
    int hips = -1, chest = -1, leg[2] = {-1, -1}, arm[2] = {-1, -1}, head_root = -1;
    for (int j : joints) {
        int a, b;
        std::vector<int> rest;
        if (!mirrored_pair(t, j, a, b, rest)) continue;
        for (int r : rest)
            for (int k : joints) {
                int a2, b2;
                std::vector<int> rest2;
                if (k == j || !in_subtree(t, r, k) || !mirrored_pair(t, k, a2, b2, rest2)) continue;
                hips = j, chest = k, leg[0] = a, leg[1] = b, arm[0] = a2, arm[1] = b2, head_root = rest2[0];
                break;
            }
        if (hips >= 0) break;
    }
    if (hips < 0) {
        why = "no joint with two mirrored leg chains under which a second joint carries two mirrored arm chains";
        return false;
    }
    const std::vector<int> lc[2] = {chain(t, leg[0]), chain(t, leg[1])}, ac[2] = {chain(t, arm[0]), chain(t, arm[1])};
    const std::vector<int> hc = chain(t, head_root);
    if (lc[0].size() < 3 || ac[0].size() < 3) {
        why = "the leg or arm chains have fewer than 3 joints (hip, knee, ankle; shoulder, elbow, wrist)";
        return false;
    }
    // Left and right: up = hips -> head, forward = ankle -> toe (or the mesh's toes).
    const glm::dvec3 up = pos(c, hc.back()) - pos(c, hips);
    glm::dvec3 fwd(0);
    const size_t lb[2] = {long_bones(c, lc[0]), long_bones(c, lc[1])};
    const bool toes = lc[0].size() >= lb[0] + 4 && lc[1].size() >= lb[1] + 4;
    if (toes)
        for (int s = 0; s < 2; ++s) fwd += pos(c, lc[s][lb[s] + 3]) - pos(c, lc[s][lb[s] + 2]);
    fwd -= glm::dot(fwd, up) / std::max(1e-30, glm::dot(up, up)) * up;
    if (glm::length(fwd) < 1e-9 * std::max(1e-30, glm::length(up))) {
        const int k = glm::abs(up).x > glm::abs(up).y && glm::abs(up).x > glm::abs(up).z ? 0 : glm::abs(up).y > glm::abs(up).z ? 1 : 2;
        static const Axis pos_axis[3] = {Axis::PosX, Axis::PosY, Axis::PosZ}, neg_axis[3] = {Axis::NegX, Axis::NegY, Axis::NegZ};
        const ShapeOrientation so = shape_orientation(c.positions, up[k] >= 0 ? pos_axis[k] : neg_axis[k], Axis::Auto);
        const Axis f = so.forward;
        fwd = glm::dvec3(f == Axis::PosX ? 1 : f == Axis::NegX ? -1 : 0, f == Axis::PosY ? 1 : f == Axis::NegY ? -1 : 0,
                         f == Axis::PosZ ? 1 : f == Axis::NegZ ? -1 : 0);
    }
    const glm::dvec3 left = glm::cross(up, fwd);
    const int ll = glm::dot(pos(c, lc[0][0]) - pos(c, hips), left) >= glm::dot(pos(c, lc[1][0]) - pos(c, hips), left) ? 0 : 1;
    const int al = glm::dot(pos(c, ac[0].back()) - pos(c, chest), left) >= glm::dot(pos(c, ac[1].back()) - pos(c, chest), left) ? 0 : 1;
    m[(int)CJ::hips] = hips;
    // Spine: the joints between the hips and the chest.
    std::vector<int> spine;
    for (int p = t.parent[chest]; p >= 0 && p != hips; p = t.parent[p]) spine.insert(spine.begin(), p);
    const CJ spines[3] = {CJ::spine, CJ::spine1, CJ::spine2};
    for (size_t i = 0; i < spine.size() && i < 3; ++i) m[(int)spines[i]] = spine[i];
    if (spine.empty()) m[(int)CJ::spine] = chest;
    m[(int)CJ::chest] = chest;
    m[(int)CJ::neck] = hc.front();
    m[(int)CJ::head] = hc.size() > 1 ? hc[1] : hc.front();
    for (int s = 0; s < 2; ++s) {
        const bool is_left = s == 0;
        const std::vector<int>& l = lc[is_left ? ll : 1 - ll];
        const size_t h = long_bones(c, l);
        m[(int)(is_left ? CJ::hip_l : CJ::hip_r)] = l[h];
        m[(int)(is_left ? CJ::knee_l : CJ::knee_r)] = l[h + 1];
        m[(int)(is_left ? CJ::ankle_l : CJ::ankle_r)] = l[h + 2];
        const std::vector<int>& a = ac[is_left ? al : 1 - al];
        const size_t o = long_bones(c, a);
        if (o) m[(int)(is_left ? CJ::clavicle_l : CJ::clavicle_r)] = a[o - 1];
        m[(int)(is_left ? CJ::shoulder_l : CJ::shoulder_r)] = a[o];
        m[(int)(is_left ? CJ::elbow_l : CJ::elbow_r)] = a[o + 1];
        m[(int)(is_left ? CJ::wrist_l : CJ::wrist_r)] = a[o + 2];
    }
    why = "read off the joint tree: hips with two mirrored leg chains, chest with two mirrored arm chains, left side from " +
          std::string(toes ? "the toes' joints" : "the mesh's toes");
    return true;
}

}  // namespace pneuma::baker::detail
