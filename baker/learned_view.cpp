// Learned model -> BreathingModelView (see learned_view.hpp).
#include "pneuma/baker/learned_view.hpp"

#include <cstring>
#include <map>

#include "pneuma/baker/breathscape.hpp"
#include "pneuma/baker/io.hpp"
#include "pneuma/baker/poisson.hpp"

namespace pneuma::baker {
namespace {

// Part of the project's template (body_template.cpp, the SCAPE segmentation) -> the canonical
// joint that rotates it (joint_map.hpp) and the part it hangs from.
struct PartJoint {
    const char* part;
    const char* joint;
    const char* parent;  // nullptr: the root
};
constexpr PartJoint kPartJoints[] = {
    {"pelvis", "hips", nullptr},          {"abdomen", "spine", "pelvis"},      {"chest", "chest", "abdomen"},
    {"neck", "neck", "chest"},            {"head", "head", "neck"},            {"l_clavicle", "clavicle_l", "chest"},
    {"r_clavicle", "clavicle_r", "chest"}, {"l_upper_arm", "shoulder_l", "l_clavicle"},
    {"r_upper_arm", "shoulder_r", "r_clavicle"}, {"l_forearm", "elbow_l", "l_upper_arm"},
    {"r_forearm", "elbow_r", "r_upper_arm"}, {"l_hand", "wrist_l", "l_forearm"}, {"r_hand", "wrist_r", "r_forearm"},
    {"l_thigh", "hip_l", "pelvis"},       {"r_thigh", "hip_r", "pelvis"},      {"l_shin", "knee_l", "l_thigh"},
    {"r_shin", "knee_r", "r_thigh"},      {"l_foot", "ankle_l", "l_shin"},     {"r_foot", "ankle_r", "r_shin"},
};

}  // namespace

Status model_view_from_learned(const LearnedModel& model, const std::string& name, BreathingModelView& out) {
    const TemplateMesh& mesh = model.mesh;
    const size_t V = mesh.vertex_count(), F = mesh.triangle_count(), P = model.part_count(), M = model.basis_count;
    if (model.bases.size() != M * F * 9) return Status::error(name + ": bases: expected " + std::to_string(M * F * 9) + " floats");
    BreathingModelView v;
    v.name = name;
    v.vertices = mesh.vertices;
    v.triangles = mesh.triangles;
    v.part = mesh.part;
    v.region = mesh.region;
    v.part_names = mesh.part_names;
    v.anchor = mesh.anchor;
    v.basis_count = (uint32_t)M;

    // U_m = the displacement G_m produces on the template: the Poisson step is linear in the
    // matrices, so Poisson(I + G_m) - Poisson(I) is the displacement solve of G_m alone (G_m is
    // additive to D in eq. 4, here with D = I and no pose). As on the bake's Poisson solves, the
    // parts breathing leaves still are held (held_template_vertices: head, hands and forearms,
    // feet, legs below the crotch): a learned G_m is non-zero over the whole connected body, and
    // a chest that grows taller would otherwise lift the head and stretch the legs.
    std::vector<uint32_t> fixed;
    {
        const std::vector<uint8_t> held = held_template_vertices(mesh.vertices, mesh.triangles, mesh.part, mesh.part_names);
        for (size_t i = 0; i < V; ++i)
            if (held[i]) fixed.push_back((uint32_t)i);
    }
    DisplacementPoisson solver;
    if (Status s = solver.init(mesh.vertices, mesh.triangles, mesh.anchor, fixed); !s) return Status::error(name + ": " + s.message());
    std::vector<double> g(F * 9), u;
    v.displacement.resize(M);
    v.gradients.resize(M);
    for (size_t m = 0; m < M; ++m) {
        const float* G = model.bases.data() + m * F * 9;
        v.gradients[m].assign(G, G + F * 9);
        for (size_t i = 0; i < F * 9; ++i) g[i] = (double)G[i];
        solver.solve(g.data(), u);
        v.displacement[m].resize(V * 3);
        for (size_t i = 0; i < V * 3; ++i) v.displacement[m][i] = (float)u[i];
    }

    const pn_weight_table_header& th = model.table_header;
    v.s_knots = th.s_knots;
    v.s_min = th.s_min, v.s_max = th.s_max, v.v_min = th.v_min, v.v_max = th.v_max;
    v.table = model.table;

    // Pose: pose_coef[g][part][c][3] (c: 0 intercept, 1 slope), world frame.
    if (model.pose_coef.size() == 2 * P * 2 * 3) {
        std::map<std::string, size_t> index;
        for (size_t p = 0; p < P; ++p) index[mesh.part_names[p]] = p;
        auto coef = [&](int gi, size_t p, int c, int k) { return model.pose_coef[((gi * P + p) * 2 + c) * 3 + k]; };
        for (const PartJoint& pj : kPartJoints) {
            auto it = index.find(pj.part);
            if (it == index.end()) continue;
            const auto parent = pj.parent ? index.find(pj.parent) : index.end();
            RawPoseJoint j;
            j.name = pj.joint;
            bool moves = false;
            for (int gi = 0; gi < 2; ++gi)
                for (int c = 0; c < 2; ++c)
                    for (int k = 0; k < 3; ++k) {
                        float r = coef(gi, it->second, c, k);
                        if (parent != index.end()) r -= coef(gi, parent->second, c, k);
                        j.coef[gi][c][k] = r;
                        moves = moves || r != 0.f;
                    }
            if (moves) v.pose.push_back(j);
        }
    }
    const int genders = (model.has_gender[0] ? 1 : 0) + (model.has_gender[1] ? 1 : 0);
    v.rest_volume_l = genders == 0 ? (float)mesh_volume_l(mesh, mesh.vertices.data())
                                   : (model.rest_volume_l[0] * model.has_gender[0] + model.rest_volume_l[1] * model.has_gender[1]) / genders;
    v.provenance = "learned model " + name + " (" + std::to_string(model.subject_count) + " subjects, " +
                   std::to_string(model.scan_count) + " scans, " + std::to_string(M) + " components)";
    if (Status s = validate_model_view(v); !s) return s;
    out = std::move(v);
    return {};
}

Status load_model_view(const std::string& path, BreathingModelView& out) {
    AlignedBytes bytes;
    if (Status s = read_file(path, bytes); !s) return s;
    LearnedModel model;
    if (Status s = read_model(std::span<const uint8_t>(bytes.data(), bytes.size()), path, model); !s) return s;
    return model_view_from_learned(model, path, out);
}

}  // namespace pneuma::baker
