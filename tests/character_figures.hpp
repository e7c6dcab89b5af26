// What a user gets from a bake, measured on the character's own mesh by the tests' own code
// (surface_measure.hpp), off the table's knots: the real-character tests assert these figures
// and `pneuma_character_figures` prints them as the table in docs/characters.md.
#pragma once

#include <string>
#include <vector>

#include "character_variants.hpp"
#include "pneuma/baker/bake.hpp"

namespace pneuma::test {

struct CharacterFigures {
    std::string name, path_kind, measurement;
    double height_m = 0, rest_volume_l = 0;
    double shape_volume_l = 0;  // the whole figure the fitted template should resemble (TestCharacter::shape_triangles)
    double dv_at[3] = {0, 0, 0};  // volume change at s = 0.5, v = 1, 2, 3 L
    // Over s in {0.1, 0.35, 0.6, 0.85} x v in {-0.7, 0.4, 1.3, 2.6} L (off the knots):
    double max_volume_error = 0;  // max |dV - v| / max(|v|, 0.5 L)
    double max_share_error = 0;   // max |chest share - s| (|v| >= 0.5 L)
    double max_still_mm = 0;      // head, hands, feet (the tests' own geometric definitions)
    // Chest breathing (s = 1) at v = 3 L (or the asset's v_max):
    double crotch = 0;            // the crotch's height / body height (the tests' own slicing)
    double legs_p95_mm = 0;       // legs below the crotch, above 10% of the height
    double torso_max_mm = 0;      // the bake's torso class
    double outside_ratio = 0;     // max over the other classes beyond 3% of the height from the torso / torso max
    // |delta|-weighted height of the motion as a fraction of the body's height (0 the soles,
    // 1 the top of the head), chest breathing (s = 1) and stomach breathing (s = 0).
    double chest_centroid = 0, stomach_centroid = 0;
    double proxy_volume_l = 0;    // the fitted template's rest volume (0: exact path)
    // The bake's chest / stomach labels: rest volume ratio (1 by the definition) and how far the
    // highest stomach triangle lies above the lowest chest triangle (fraction of the height).
    double region_volume_ratio = 0, region_overlap = 0;
    double report_volume_error = 0, report_share_error = 0;  // what the bake report claims
    double calibration_scale_min = 0, calibration_scale_max = 0;
    double seconds = 0;
    std::string error;  // non-empty when the bake failed
};

// Bakes `model` onto `c` with `options` and measures the result; `result`, when given, receives
// the bake.
CharacterFigures measure_character(const baker::BreathingModelView& model, const TestCharacter& c, const baker::BakeOptions& options,
                                   baker::BakeResult* result = nullptr);

// The default body (the model's template itself, exact path).
CharacterFigures measure_template(const baker::BreathingModelView& model, const baker::BakeOptions& options);

// Markdown table rows.
std::string figures_table(const std::vector<CharacterFigures>& rows);

}  // namespace pneuma::test
