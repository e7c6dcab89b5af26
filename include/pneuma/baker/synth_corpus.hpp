// The synthetic breathing-scan corpus: subjects drawn from the shape space, scanned at random
// instants of their breathing cycles in three trials (normal, chest, stomach) plus the
// extremes (full inhale, full exhale), as the paper's capture sessions did. Written as a
// corpus directory (docs/format.md, "Scan corpus"):
//   DIR/manifest.json      template, part labels, regions, anchor, scans (what `learn` reads)
//   DIR/template.ply       the template mesh (binary little-endian PLY with faces)
//   DIR/scans/*.ply        one mesh per scan, template vertex order
//   DIR/ground_truth.json  true v, s, pose and shape per scan and subject (tests only)
// The same options and seed give the same bytes (subjects are independent streams, so the
// worker count does not matter).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/breathing.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct SynthOptions {
    int subjects = 4;
    int scans_per_trial = 3;   // normal, chest and stomach trials
    int extremes = 2;          // scans each of full inhale and full exhale
    uint64_t seed = 1;
    bool scan_faces = false;   // also write faces into every scan PLY
    int threads = 0;           // 0: hardware concurrency
    Progress progress;
};

struct SynthSummary {
    size_t scans = 0;
    size_t bytes = 0;
    double seconds = 0;
};

// Writes the corpus into `dir`, which must not exist or be empty. Builds everything in a
// sibling "<dir>.partial" directory and renames it at the end, so a failed or cancelled run
// leaves no partial corpus.
Status write_synthetic_corpus(const RiggedBody& tmpl, const SynthOptions& options, const std::string& dir,
                              SynthSummary* summary = nullptr);

// The ground truth of a synth corpus (DIR/ground_truth.json), for tests and evaluation only:
// learn never reads it. Rebuild a subject's generator with
//   Breather(tmpl, make_body(tmpl, subject.shape), subject.traits)
// (the same template as the corpus): its chest_field() / stomach_field() are the true
// breathing directions of that subject.
struct SynthSubjectTruth {
    std::string id;
    ShapeParams shape;
    BreathingTraits traits;
    double rest_volume_l = 0;
};
struct SynthScanTruth {
    std::string file, subject, trial;
    double v_l = 0, s = 0;  // targets
    double volume_change_l = 0, chest_change_l = 0, stomach_change_l = 0, chest_share = 0;  // achieved
};
struct SynthTrialTruth {
    std::string subject, trial;
    uint32_t scans = 0;
    double s = 0;        // the trial's drawn type (its scans vary around it by 0.02 SD)
    double s_fit = NAN;  // the type of the trial's least-squares line (see synth_corpus.cpp); NaN: none
};
struct SynthGroundTruth {
    uint64_t seed = 0;
    std::vector<SynthSubjectTruth> subjects;
    std::vector<SynthScanTruth> scans;  // manifest order
    std::vector<SynthTrialTruth> trials;
};
Status read_synth_ground_truth(const std::string& dir, SynthGroundTruth& out);

// Binary little-endian PLY with float x, y, z and (optionally) uchar-count int faces.
std::vector<uint8_t> encode_ply(const std::vector<Vec3>& positions, const std::vector<Triangle>* faces);
// Reads a PLY (binary little-endian or ASCII): vertex x, y, z (float or double) and faces if
// present (polygons are fanned into triangles). Errors name the file and header line.
Status read_ply_mesh(const std::string& path, TriMesh& out);

// The trials, in manifest spelling.
constexpr const char* kTrialNames[5] = {"normal", "chest", "stomach", "full_inhale", "full_exhale"};

}  // namespace pneuma::baker
