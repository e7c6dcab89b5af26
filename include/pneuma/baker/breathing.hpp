// The physiological breathing generator: turns a shaped body at rest (end of a quiet
// expiration, functional residual capacity) into the body at lung volume change v (litres,
// negative below rest) with chest share s (the rib-cage fraction of the volume change).
//
// Two smooth displacement fields per subject (../shared/PHYSIOLOGY.md, "Where the body moves"):
// - chest: "pump handle" motion of the sternum and upper ribs, up and forward together, and
//   "bucket handle" motion of the lower ribs sideways (De Groote 1997), a little on the back;
// - abdomen: the belly pushed forward and sideways, the umbilicus forward only, peaking near
//   the navel, spreading lower and wider with belly fat.
// Breathing-correlated pose (kept separate from v, as Smith & Mead 1986 advise): thoracic spine
// extension over the full range of about 16 +- 5 degrees between full expiration and full
// inspiration, mostly in the lower thoracic segments (Burgos 2021); shoulder rise near full
// inspiration (up to ~1 cm, est); forward/back rocking of the whole body about the ankles,
// larger in women (est). Non-breathing noise: small random pose drift between scans and
// registration noise of about 1 mm RMS (smooth over a few centimetres).
//
// Calibration: the two field amplitudes are solved (chord Newton, Jacobian from the rest
// shape) on the final mesh, pose and noise included, so that the closed mesh's volume change
// equals v and the chest share equals s, by the project's one definition (template_mesh.hpp,
// chest_share: the closed chest region's volume change over the closed chest + stomach
// regions' change, paper sections 3.1 and 6.2; regions from body_template.hpp). Tests check
// both to 1% and 0.02. The fields are the generator's ground truth: chest_field() and
// stomach_field() (a corpus's subjects are rebuilt from its ground_truth.json, see
// synth_corpus.hpp, read_synth_ground_truth).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/shape_space.hpp"
#include "pneuma/baker/template_mesh.hpp"

namespace pneuma::baker {

// Per-subject breathing parameters (drawn by make_breather from the subject's shape).
struct BreathingTraits {
    double age = 35;
    double vital_capacity_l = 4.5;      // GLI 2021 (Hall et al.) from sex, age and height
    double erv_l = 1.4;                 // expiratory reserve: full expiration is v = -erv
    double ic_l = 3.1;                  // inspiratory capacity: full inspiration is v = +ic
    double tidal_l = 0.5;               // resting tidal volume
    double normal_share = 0.7;          // chest share of quiet standing breaths
    double pump = 0.65;                 // pump-handle share of the chest field (rest: bucket)
    double belly_peak = 0;              // belly peak height offset, fraction of stature
    double belly_lateral = 0.35;        // sideways / forward ratio of the belly motion
    double kyphosis_range_deg = 16;     // thoracic extension, full expiration to full inspiration
    double shoulder_rise_m = 0.006;     // at full inspiration
    double rock_deg_per_l = 0.2;        // whole-body pitch (backwards) per litre
    double drift_deg = 1.0;             // SD of the random pose drift between scans
    double noise_mm = 1.0;              // registration noise, RMS
};

// The breathing pose of one scan: correlated with v plus random drift (degrees, metres).
struct BreathingPose {
    double spine_extension_deg = 0;   // total over spine1, spine2, chest
    double shoulder_rise_m = 0;
    double rock_deg = 0;
    std::array<std::array<double, 3>, JOINT_COUNT> drift_deg{};  // per joint XYZ Euler angles
};

struct BreathTarget {
    double v_l = 0;     // lung volume change from rest
    double s = 0.7;     // chest share
    uint64_t seed = 0;  // pose drift and noise; 0 = no drift, no noise
    bool pose = true;   // false: the breathing fields only (no correlated pose, for pictures)
};

struct BreathScan {
    std::vector<Vec3> positions;
    BreathingPose pose;
    double chest_amplitude = 0, stomach_amplitude = 0;  // solved field amplitudes
    double volume_change_l = 0;   // achieved (mesh volume minus rest volume)
    double chest_change_l = 0;    // achieved volume change of the closed chest region
    double stomach_change_l = 0;  // and of the closed stomach region
    double chest_share = 0;       // achieved chest share: chest / (chest + stomach) change
    int iterations = 0;
};

// One subject's breathing: traits, fields and the template structure it needs. Keeps a
// reference to `tmpl`, which must outlive it; breathe() is const and thread-safe.
class Breather {
public:
    Breather(const RiggedBody& tmpl, const ShapedBody& body, const BreathingTraits& traits);
    const BreathingTraits& traits() const { return traits_; }
    const ShapedBody& body() const { return body_; }
    // The body at the target volume and chest share (see the file comment).
    BreathScan breathe(const BreathTarget& target) const;
    // Unit fields (metres per unit amplitude, peak about 1 cm), for pictures and tests.
    const std::vector<Vec3>& chest_field() const { return chest_; }
    const std::vector<Vec3>& stomach_field() const { return stomach_; }
    double rest_volume_l() const { return rest_volume_; }
    const TorsoVolumes& rest_torso_l() const { return rest_torso_; }
    // Volumes (litres) of a mesh in template topology: whole body, and the closed chest and
    // stomach regions (chest_share(rest_torso_l(), torso_volumes_l(p)) is the chest share).
    double volume_l(const std::vector<Vec3>& p) const;
    TorsoVolumes torso_volumes_l(const std::vector<Vec3>& p) const;

private:
    void pose_and_noise(const BreathTarget& target, BreathingPose& pose, std::vector<Vec3>& noise) const;
    void apply(double ac, double as, const BreathingPose& pose, const std::vector<Vec3>& noise,
               std::vector<Vec3>& out) const;
    const RiggedBody& tmpl_;
    ShapedBody body_;
    BreathingTraits traits_;
    std::vector<Vec3> chest_, stomach_;
    TorsoRegions torso_;
    Adjacency adjacency_;
    double rest_volume_ = 0;
    TorsoVolumes rest_torso_;
    std::array<double, 6> jacobian_{};  // d(total, chest, stomach)/d(ac, as), litres per unit
};

// Draws per-subject traits (age 20-60, GLI lung volumes, breathing style, pose coupling).
BreathingTraits sample_traits(Rng& rng, const ShapedBody& body);

}  // namespace pneuma::baker
