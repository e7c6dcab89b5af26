// The body template: a closed, genus-0 triangle mesh of a human in an A-pose (metres, Y up,
// facing +Z, feet on y = 0) with a named joint hierarchy, smooth skin weights, the 19-part
// SCAPE segmentation and the chest / stomach breathing regions.
//
// build_default_template() makes Pneuma's own procedural body (no external asset): a smooth
// implicit surface (blended lofted torso, tapered limbs, head features) meshed by marching
// tetrahedra and remeshed isotropically to 10,000-12,000 vertices. rig_body() derives parts,
// regions and weights for any A-pose body mesh from its joint positions, so user meshes get
// the same structure (see mesh_import.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/mesh.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// Joint hierarchy. Left is +X (the character faces +Z).
enum Joint : uint8_t {
    J_HIPS, J_SPINE, J_SPINE1, J_SPINE2, J_CHEST, J_NECK, J_HEAD,
    J_L_CLAVICLE, J_L_SHOULDER, J_L_ELBOW, J_L_WRIST,
    J_R_CLAVICLE, J_R_SHOULDER, J_R_ELBOW, J_R_WRIST,
    J_L_HIP, J_L_KNEE, J_L_ANKLE, J_L_TOE,
    J_R_HIP, J_R_KNEE, J_R_ANKLE, J_R_TOE,
    JOINT_COUNT
};
// Name ("hips", "spine", ..., "l_shoulder", ...) and parent (-1 for the root) of a joint.
const char* joint_name(int joint);
int joint_parent(int joint);

// The 19 SCAPE parts (Anguelov et al. 2005).
enum Part : uint8_t {
    P_HEAD, P_NECK, P_CHEST, P_ABDOMEN, P_PELVIS,
    P_L_CLAVICLE, P_R_CLAVICLE, P_L_UPPER_ARM, P_R_UPPER_ARM, P_L_FOREARM, P_R_FOREARM,
    P_L_HAND, P_R_HAND, P_L_THIGH, P_R_THIGH, P_L_SHIN, P_R_SHIN, P_L_FOOT, P_R_FOOT,
    PART_COUNT
};
const char* part_name(int part);

// Breathing regions of the torso (per face).
enum Region : uint8_t { R_NONE = 0, R_CHEST = 1, R_STOMACH = 2 };
const char* region_name(int region);

// Landmark points a rig knows beyond its joints (A-pose rest positions).
struct BodyLandmarks {
    double stature = 0;        // top of head (y; feet are on y = 0)
    double crotch_y = 0;
    double navel_y = 0;
    double rib10_y = 0;        // lowest rib, lateral (costal margin)
    double xiphoid_y = 0;
    double nipple_y = 0;
    double sternal_notch_y = 0;
    double chin_y = 0;
    Vec3 l_hand_tip, r_hand_tip, l_toe_tip, r_toe_tip, l_heel, r_heel;
};

struct SkinWeights {
    static constexpr int kMax = 4;
    std::vector<std::array<uint8_t, kMax>> joints;  // per vertex
    std::vector<std::array<float, kMax>> weights;   // per vertex, sum 1, descending
};

struct RiggedBody {
    TriMesh mesh;
    std::array<Vec3, JOINT_COUNT> joints{};  // rest positions (world space, A-pose)
    BodyLandmarks landmarks;
    SkinWeights skin;
    std::vector<uint8_t> face_part;    // Part per triangle
    std::vector<uint8_t> face_region;  // Region per triangle
    double split_y = 0;                // height of the chest / stomach split
    std::string name = "pneuma-default-body";
};

struct TemplateOptions {
    size_t target_vertices = 11000;  // the remesher lands within +-250
    double grid_cell_m = 0.009;      // marching-tetrahedra sampling
};

// Builds the procedural default body template (deterministic: same options, same mesh).
// Takes about 10 s of CPU (Release): callers share one through default_template().
RiggedBody build_default_template(const TemplateOptions& options = {});

// The default template, built once per process and shared (thread-safe). When the
// environment variable PNEUMA_TEMPLATE_CACHE names a file, the template is read from it if
// it holds a valid cache of this version, and otherwise built and written there (the tests
// and repeated pneuma-bake runs use this to skip the ~10 s build).
const RiggedBody& default_template();

// Derives parts, breathing regions, split height and skin weights of `body` from its mesh and
// joints (A-pose, Y up, facing +Z, feet on y = 0). Landmarks must be filled in.
Status rig_body(RiggedBody& body);

// Skin weights per joint for one vertex, dense (JOINT_COUNT values).
std::array<float, JOINT_COUNT> dense_weights(const SkinWeights& skin, uint32_t vertex);

// The torso faces (chest, abdomen, pelvis parts) split at height y into the two regions,
// returned as capped regions (chest first). Used to pick split_y and to measure breathing.
std::array<CappedRegion, 2> breathing_regions(const RiggedBody& body);

}  // namespace pneuma::baker
