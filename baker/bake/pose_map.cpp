// The breathing pose (paper eqs. 9-10) onto the character's joints: the model's rotation per
// canonical joint, in the template's world frame, converted to each joint's local frame,
// r_local = R_joint_world^T R_frame^T r_world (the delta composes on the right of the joint's
// local rotation). Several canonical joints on one node add up.
#include <cmath>
#include <map>

#include "../character_internal.hpp"
#include "context.hpp"

namespace pneuma::baker::bake {

Status map_pose(Context& cx) {
    BakeReport& rep = cx.out.report;
    RawBaked& raw = cx.out.raw;
    const Character& ch = cx.ch;
    if (!cx.o.pose || cx.model.pose.empty()) return {};
    if (!cx.mapped) {
        rep.notes.push_back("no breathing pose: the character has no mapped skin");
        return {};
    }
    const detail::Mat3 Rf = ch.frame.rotation;
    std::map<std::string, RawPoseJoint> joints;
    std::vector<std::string> order;
    for (const RawPoseJoint& pj : cx.model.pose) {
        CanonicalJoint cj;
        canonical_joint_from_name(pj.name, &cj);
        const int node = cx.jm.node[(int)cj];
        if (node < 0) {
            rep.notes.push_back("pose joint '" + pj.name + "' has no joint on the character; skipped");
            continue;
        }
        const std::string& nm = ch.nodes[node].name;
        if (nm.empty() || nm.size() >= PN_JOINT_NAME_SIZE) {
            rep.notes.push_back("pose joint '" + pj.name + "': node name empty or longer than 47 bytes; skipped");
            continue;
        }
        detail::Mat3 Rw = detail::linear_part(ch.nodes[node].world);
        for (int c = 0; c < 3; ++c) {  // remove scale
            const double l = std::sqrt(Rw[c * 3] * Rw[c * 3] + Rw[c * 3 + 1] * Rw[c * 3 + 1] + Rw[c * 3 + 2] * Rw[c * 3 + 2]);
            if (l > 0)
                for (int r = 0; r < 3; ++r) Rw[c * 3 + r] /= l;
        }
        const detail::Mat3 A = detail::mul(detail::transpose(Rw), detail::transpose(Rf));
        if (!joints.count(nm)) {
            RawPoseJoint j;
            j.name = nm;
            joints[nm] = j;
            order.push_back(nm);
        }
        for (int g = 0; g < 2; ++g)
            for (int c = 0; c < 2; ++c) {
                const detail::Vec3 r{pj.coef[g][c][0], pj.coef[g][c][1], pj.coef[g][c][2]};
                const detail::Vec3 l = detail::mul(A, r);
                for (int k = 0; k < 3; ++k) joints[nm].coef[g][c][k] += (float)l[k];
            }
    }
    for (const std::string& n : order) raw.joints.push_back(joints[n]);
    rep.pose_joints = (uint32_t)raw.joints.size();
    return {};
}

}  // namespace pneuma::baker::bake
