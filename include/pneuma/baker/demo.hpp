// `pneuma-bake demo`: the whole pipeline in one command, for a first look (README, issue 8).
// the default learned model (or synth a corpus -> learn -> compact: .pnml + training report) -> bake onto the default body and
// a second, clearly different shape-space body (.pnb, GLB with morph targets and a breathing
// animation, heat maps, bake reports) -> a breath clip (procedural, or the real recording
// when given) -> an HTML page (index.html) that shows all of it, and the breath studio (studio/).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct DemoOptions {
    std::string out = "pneuma-demo";  // output folder (created; its corpus/ subfolder is replaced)
    // The synthetic corpus when learning in the run: the default model's settings
    // (scripts/default-model.sh: 2,842 scans, about 80 s to synthesise and learn on 2 cores);
    // the learned model is stored compact like the default one (model_compact.hpp).
    int subjects = 58;
    int scans_per_trial = 15;
    uint64_t seed = 1;
    float clip_seconds = 30.f;        // procedural clip length (rest breathing)
    std::string recording;            // a respiration CSV (belt at 100 Hz); empty: procedural clip
    // A learned model (.pnml) to use instead of synthesising a corpus and learning one (then
    // subjects, scans_per_trial and seed are unused), and the folder of its training report
    // (`pneuma-bake learn --report`), copied into out/model_report for the page. pneuma-bake
    // demo passes the default model that ships with it (docs/default-model.md).
    std::string model, model_report;
    // The breath studio (studio/, studio.hpp): the page folder (share/pneuma/studio; empty or not
    // built: no studio, with a note) and the character it shows, baked here (a glTF/GLB, e.g.
    // CesiumMan with its walk; empty: the default body's GLB).
    std::string studio_page_dir, studio_character;
};

struct DemoResult {
    std::vector<std::string> written;  // every file, relative to out
    std::vector<std::string> notes;    // weak-model warnings and bake notes worth reading
};

// Runs the demo. `say` receives one line per step (progress for humans); `progress` the
// fraction of the whole run. Every file is written through write_file_atomic.
Status run_demo(const DemoOptions& options, const std::function<void(const std::string&)>& say, const Progress& progress,
                DemoResult& out);

}  // namespace pneuma::baker
