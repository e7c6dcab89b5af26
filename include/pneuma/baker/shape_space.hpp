// The shape space over a rigged body template: sex, height, BMI, muscularity and a few
// proportion terms, keeping vertex correspondence (every shaped body has the template's
// topology and vertex order).
//
// A body is made by scaled-skeleton skinning: every joint gets an affine map (length factor
// along its bone, girth factors across it, joint positions re-chained down the hierarchy),
// vertices blend those maps with their skin weights, the female bust is added as a smooth
// displacement, and the result is scaled to the requested stature with the soles on y = 0.
// Girth is then solved (secant iterations) so that the mesh volume equals mass / 1.03 kg/L
// with mass = BMI x height^2: human whole-body density is about 1.03 kg/L (Siri 1956 at
// ~28% fat; ../shared/ANTHROPOMETRY.md sec. 3). Sex and muscularity move where the girth
// goes (android vs gynoid fat, deltoids / pectorals / thighs); BMI sets how much there is.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pneuma/baker/body_template.hpp"

namespace pneuma::baker {

enum class BodySex : uint8_t { male, female };
const char* sex_name(BodySex sex);

struct ShapeParams {
    BodySex sex = BodySex::male;
    double height_m = 1.75;   // stature, 1.50-1.95
    double bmi = 24.0;        // 18-35
    double muscularity = 0;   // -1 (slight) .. +1 (athletic)
    // Proportions, in units of about 2 SD of the ANSUR II ratio to stature (-1 .. +1).
    double leg_length = 0;      // legs longer (+) at equal stature
    double arm_length = 0;
    double shoulder_width = 0;
    double hip_width = 0;
    double bust = 0.5;          // female bust prominence, 0 (flat) .. 1 (large); ignored for men
};

// A body made from the template: same topology and vertex order, moved joints and landmarks.
struct ShapedBody {
    ShapeParams params;
    std::vector<Vec3> positions;
    std::array<Vec3, JOINT_COUNT> joints{};
    BodyLandmarks landmarks;
    double girth = 0;      // the solved girth variable (0 = template)
    double volume_l = 0;   // mesh volume, litres
};

// Target volume in litres for a shape: BMI x height^2 / 1.03.
double target_volume_l(const ShapeParams& params);

// Makes a body of the given shape from a rigged template (deterministic).
ShapedBody make_body(const RiggedBody& tmpl, const ShapeParams& params);

// Small deterministic random generator (splitmix64 + xoshiro256**, Box-Muller normals), so
// that corpora are bit-identical across compilers and standard libraries.
class Rng {
public:
    explicit Rng(uint64_t seed);
    uint64_t next();
    double uniform();                                 // [0, 1)
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    double normal();                                  // mean 0, SD 1
    double normal(double mean, double sd) { return mean + sd * normal(); }

private:
    uint64_t s_[4];
};

// Draws a plausible subject of the given sex: height and BMI from ANSUR II means and SDs
// (M 1756 +- 69 mm, BMI 27.7 +- 4.0; F 1629 +- 64 mm, BMI 25.5 +- 3.5; Gordon et al. 2014),
// clamped to 1.50-1.95 m and BMI 18-35, proportions and muscularity as normals.
ShapeParams sample_shape(Rng& rng, BodySex sex);

}  // namespace pneuma::baker
