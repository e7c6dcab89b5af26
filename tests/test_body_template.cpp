// The procedural default body template: topology, quality, orientation, parts, regions, skin.
#include <doctest/doctest.h>

#include <algorithm>
#include <set>
#include <string>

#include "pneuma/baker/body_template.hpp"

using namespace pneuma::baker;

TEST_CASE("default template is a closed, oriented, genus-0 2-manifold of 10,000-12,000 vertices") {
    const RiggedBody& b = default_template();
    const TopologyReport r = check_topology(b.mesh.positions.size(), b.mesh.triangles);
    INFO(r.summary());
    CHECK(r.closed());
    CHECK(r.manifold());
    CHECK(r.oriented());
    CHECK(r.components == 1);
    CHECK(r.euler == 2);
    CHECK(r.unused_vertices == 0);
    CHECK(b.mesh.positions.size() >= 10000);
    CHECK(b.mesh.positions.size() <= 12000);
    // Outward orientation: positive enclosed volume.
    CHECK(mesh_volume(b.mesh.positions, b.mesh.triangles) > 0.05);
}

TEST_CASE("default template triangles are well shaped: every angle at least 25 degrees") {
    const RiggedBody& b = default_template();
    const double min_angle = min_triangle_angle_deg(b.mesh.positions, b.mesh.triangles);
    INFO("min angle " << min_angle);
    CHECK(min_angle >= 25.0);
}

TEST_CASE("default template stands on y = 0, Y up, facing +Z, left hand at +X, in metres") {
    const RiggedBody& b = default_template();
    double min_y = 1e9, max_y = -1e9;
    for (const Vec3& p : b.mesh.positions) {
        min_y = std::min(min_y, p.y);
        max_y = std::max(max_y, p.y);
    }
    CHECK(min_y == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(max_y > 1.6);
    CHECK(max_y < 1.9);
    // The lowest vertices belong to the feet; the nose is the frontmost point of the head.
    std::vector<uint8_t> vpart(b.mesh.positions.size());
    for (size_t f = 0; f < b.mesh.triangles.size(); ++f)
        for (uint32_t v : b.mesh.triangles[f]) vpart[v] = b.face_part[f];
    double head_front = -1, head_back = 1;
    for (size_t v = 0; v < b.mesh.positions.size(); ++v) {
        const Vec3& p = b.mesh.positions[v];
        if (p.y < 0.005) CHECK((vpart[v] == P_L_FOOT || vpart[v] == P_R_FOOT));
        if (vpart[v] == P_HEAD) {
            head_front = std::max(head_front, p.z);
            head_back = std::min(head_back, p.z);
        }
    }
    CHECK(head_front > 0.08);          // nose forward (+Z)
    CHECK(head_front > -head_back);    // face in front of the skull's back
    CHECK(b.joints[J_L_WRIST].x > 0.3);
    CHECK(b.joints[J_R_WRIST].x < -0.3);
    CHECK(b.landmarks.l_toe_tip.z > b.joints[J_L_ANKLE].z + 0.1);  // toes point forward
}

TEST_CASE("default template joint hierarchy: named, parents first, children below or beside") {
    const RiggedBody& b = default_template();
    std::set<std::string> names;
    for (int j = 0; j < JOINT_COUNT; ++j) {
        names.insert(joint_name(j));
        CHECK(joint_parent(j) < j);
    }
    CHECK(names.size() == JOINT_COUNT);
    CHECK(joint_parent(J_HIPS) == -1);
    CHECK(std::string(joint_name(J_L_SHOULDER)) == "l_shoulder");
    // Spine runs upwards; limbs go outwards and downwards.
    for (int j : {J_SPINE, J_SPINE1, J_SPINE2, J_CHEST, J_NECK, J_HEAD}) CHECK(b.joints[j].y > b.joints[joint_parent(j)].y);
    for (int j : {J_L_ELBOW, J_L_WRIST, J_L_KNEE, J_L_ANKLE}) CHECK(b.joints[j].y < b.joints[joint_parent(j)].y);
    for (int j = J_L_CLAVICLE; j <= J_L_TOE; ++j) {
        if (j == J_R_CLAVICLE) j = J_L_HIP;
        const int mirror = j + (j < J_L_HIP ? J_R_CLAVICLE - J_L_CLAVICLE : J_R_HIP - J_L_HIP);
        CHECK(b.joints[j].x == doctest::Approx(-b.joints[mirror].x));
    }
}

TEST_CASE("default template: the 19 parts cover every triangle, each part is present and mirrored") {
    const RiggedBody& b = default_template();
    REQUIRE(b.face_part.size() == b.mesh.triangles.size());
    std::array<double, PART_COUNT> area{};
    for (size_t f = 0; f < b.mesh.triangles.size(); ++f) {
        REQUIRE(b.face_part[f] < PART_COUNT);
        const Triangle& t = b.mesh.triangles[f];
        const auto& P = b.mesh.positions;
        area[b.face_part[f]] += 0.5 * length(cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]));
    }
    for (int p = 0; p < PART_COUNT; ++p) {
        INFO(std::string(part_name(p)));
        CHECK(area[p] > 0.003);
    }
    for (int p : {P_L_CLAVICLE, P_L_UPPER_ARM, P_L_FOREARM, P_L_HAND, P_L_THIGH, P_L_SHIN, P_L_FOOT}) {
        INFO(std::string(part_name(p)));
        CHECK(area[p] == doctest::Approx(area[p + 1]).epsilon(0.08));  // the right part is the next id
    }
    // Each part is one connected patch (no stray islands).
    for (int p = 0; p < PART_COUNT; ++p) {
        std::vector<Triangle> tris;
        for (size_t f = 0; f < b.mesh.triangles.size(); ++f)
            if (b.face_part[f] == p) tris.push_back(b.mesh.triangles[f]);
        const TopologyReport r = check_topology(b.mesh.positions.size(), tris);
        INFO(std::string(part_name(p)));
        CHECK(r.components == 1);
    }
}

TEST_CASE("default template: chest and stomach regions have equal volume and split the torso") {
    const RiggedBody& b = default_template();
    const auto regions = breathing_regions(b);
    const double vc = capped_region_volume(regions[0], b.mesh.positions, b.mesh.triangles);
    const double vs = capped_region_volume(regions[1], b.mesh.positions, b.mesh.triangles);
    INFO("chest " << vc * 1000 << " L, stomach " << vs * 1000 << " L, split at y = " << b.split_y);
    CHECK(vc / vs == doctest::Approx(1.0).epsilon(0.02));
    CHECK(vc > 0.010);
    // The two capped regions together are the torso: less than the body, more than a third.
    const double body = mesh_volume(b.mesh.positions, b.mesh.triangles);
    CHECK(vc + vs < body);
    CHECK(vc + vs > body / 3);
    // Split between the navel and the nipples; regions only on the torso parts.
    CHECK(b.split_y > b.landmarks.navel_y);
    CHECK(b.split_y < b.landmarks.nipple_y);
    for (size_t f = 0; f < b.face_region.size(); ++f)
        if (b.face_region[f] != R_NONE)
            CHECK((b.face_part[f] == P_CHEST || b.face_part[f] == P_ABDOMEN || b.face_part[f] == P_PELVIS ||
                   b.face_part[f] == P_L_CLAVICLE || b.face_part[f] == P_R_CLAVICLE));
    // Chest openings: neck, two arms and the split; stomach: split and two legs.
    CHECK(regions[0].loop_vertices.size() == 4);
    CHECK(regions[1].loop_vertices.size() >= 2);  // the leg openings may touch at the crotch (one chain)
    CHECK(regions[1].loop_vertices.size() <= 3);
}

TEST_CASE("default template skin weights are normalised and smooth") {
    const RiggedBody& b = default_template();
    const size_t n = b.mesh.positions.size();
    REQUIRE(b.skin.joints.size() == n);
    const Adjacency adj = vertex_adjacency(n, b.mesh.triangles);
    double worst_jump = 0;
    for (uint32_t v = 0; v < n; ++v) {
        float sum = 0;
        for (int k = 0; k < SkinWeights::kMax; ++k) {
            CHECK(b.skin.weights[v][k] >= 0.f);
            sum += b.skin.weights[v][k];
        }
        REQUIRE(sum == doctest::Approx(1.0f).epsilon(1e-5));
        const auto wv = dense_weights(b.skin, v);
        for (uint32_t u : adj.of(v)) {
            const auto wu = dense_weights(b.skin, u);
            for (int j = 0; j < JOINT_COUNT; ++j) worst_jump = std::max(worst_jump, (double)std::fabs(wv[j] - wu[j]));
        }
    }
    INFO("largest weight difference between neighbours " << worst_jump);
    CHECK(worst_jump < 0.3);
}
