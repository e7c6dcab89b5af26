// Joint naming: the common skeleton conventions (Mixamo, Unreal mannequin, VRM humanoid incl.
// VRoid names, Pneuma's own) mapped onto one canonical humanoid joint set, plus user mapping
// files, and the humanoid check that decides whether skeleton alignment can be used.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

// The canonical humanoid joints (Pneuma's own names). "shoulder" is the upper-arm joint,
// "clavicle" the collar bone, "hip" the upper-leg joint, "chest" the top of the spine.
enum class CanonicalJoint : uint8_t {
    hips, spine, spine1, spine2, chest, neck, head,
    clavicle_l, clavicle_r, shoulder_l, shoulder_r, elbow_l, elbow_r, wrist_l, wrist_r,
    hip_l, hip_r, knee_l, knee_r, ankle_l, ankle_r,
    count_
};
constexpr uint32_t kCanonicalJointCount = (uint32_t)CanonicalJoint::count_;

// "hips", "clavicle_l", ...; null for out-of-range values.
const char* canonical_joint_name(CanonicalJoint j);
// The joint with that canonical name, or false.
bool canonical_joint_from_name(const std::string& name, CanonicalJoint* out);
// Whether the humanoid mapping needs this joint (spine1, spine2, chest and clavicles are optional).
bool canonical_joint_required(CanonicalJoint j);

// A user mapping: canonical name -> node name as it appears in the file.
struct UserJointMap {
    std::vector<std::pair<std::string, std::string>> entries;
};

// Reads a mapping file: a JSON object {"hips": "Bip01 Pelvis", ...}, or the same object under a
// "joints" key. Keys must be canonical names; errors name the file and key.
Status load_user_joint_map(const std::string& path, UserJointMap& out);
Status parse_user_joint_map(const std::string& json_text, const std::string& name, UserJointMap& out);

enum class AlignmentMethod { Skeleton, ShapeBased };

struct JointMapping {
    std::string convention;  // "vrm-extension", "mixamo", "unreal", "vrm", "vroid", "pneuma", "user", "none"
    std::array<int, kCanonicalJointCount> node;  // node index per canonical joint, -1 when not found
    std::vector<std::string> missing_required, missing_optional;  // canonical names
    std::vector<std::string> notes;  // derived joints (chest = neck's parent, ...) and user overrides
    bool complete = false;           // every required joint found
    AlignmentMethod fallback = AlignmentMethod::ShapeBased;  // what the bake should use
    std::string report;              // one paragraph for the bake report
    JointMapping() { node.fill(-1); }
};

// Maps the character's skin joints (all skins) onto the canonical set: a VRM extension's
// humanBones if present, else the best-matching naming convention, with `user` entries taking
// precedence. Always fills `out` (report, missing joints, fallback); returns an error naming
// the file, the skin and the missing joints when the mapping is incomplete (no skin, unnamed
// or unrecognised joints), in which case out.fallback is ShapeBased.
Status map_joints(const Character& c, const UserJointMap* user, JointMapping& out);

// Canonicalises a joint name for table matching: lower case, namespace (text up to the last
// ':' or '|') removed, and '_', '.', '-', ' ' dropped. "mixamorig:LeftArm" -> "leftarm".
std::string normalise_joint_name(const std::string& name);

struct HumanoidReport {
    bool humanoid = false;
    std::string method;  // "joints" or "shape"
    std::string reason;  // why it was accepted or refused
    float height_m = 0.f;
    int leg_sections = 0;  // cross sections (of 3) that cut exactly two legs
};

// Decides whether the character is a standing humanoid the template can be aligned to: by the
// mapped skeleton's geometry when `mapping` is complete (head above hips above knees above
// ankles, arms left and right), else by shape (taller than deep, two separate legs in
// horizontal cross sections at 10, 20 and 30% of the height). Returns an error naming the file
// and the failed test when it is not.
Status check_humanoid(const Character& c, const JointMapping* mapping, HumanoidReport& out);

// World-space (normalised frame) position of a node's origin.
std::array<double, 3> node_position(const Character& c, int node);

}  // namespace pneuma::baker
