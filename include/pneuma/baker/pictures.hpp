// The pictures `pneuma-bake render` writes: the template (shaded, and coloured by part and
// breathing region), a line-up of subjects from the shape space, and heat maps of maximum
// inhale for chest versus stomach breathing (distance from the rest shape, blue 0 to red max,
// one millimetre scale for both so they compare).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct PictureOptions {
    uint64_t seed = 1;     // which subjects the line-up shows
    int subjects = 6;      // line-up size (alternating male / female)
    int height_px = 720;
    Progress progress;
};

// Writes the PNG files into `dir` (created if missing) and lists their paths in `written`.
Status write_pictures(const RiggedBody& tmpl, const PictureOptions& options, const std::string& dir,
                      std::vector<std::string>* written = nullptr);

}  // namespace pneuma::baker
