// TEST FIXTURE (not the product's corpus generator, which is issue 3's synth): a small
// synthetic breathing corpus over a simple closed template, with known answers, so the
// learner's tests can check what it recovers. Nothing here is used by the baker library.
//
// Template: a capped tube 1.7 m tall (rings of vertices, +Z front, Y up) cut by height into
// six rigid parts (foot, legs, pelvis, stomach, chest, head); the chest part is the chest
// region, the stomach part the stomach region.
// Subject j: the template scaled (width sx = sz, height sy) plus a static belly of its own.
// Breathing: two known displacement fields in template coordinates, a chest bump and a
// stomach bump (front-weighted, radial, vanishing at the band edges), each scaled so that
// one unit adds one litre to the template. A scan of trial (j, t) at amplitude a is
//   x = Sc_j (T + belly_j + a (s_t dc + (1 - s_t) ds))
// then a random rigid motion (pose noise) and Gaussian vertex noise. So the chest share of
// every breath of the trial is s_t, exactly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pneuma/baker/corpus.hpp"
#include "pneuma/baker/learn.hpp"

namespace pneuma_test {

struct FixtureOptions {
    uint32_t rings = 48, ring_vertices = 36;  // template resolution (rings x ring_vertices + 2)
    uint32_t subjects = 8;
    uint32_t trials_per_subject = 3;
    uint32_t scans_per_trial = 8;
    float noise_mm = 0.2f;           // Gaussian vertex noise, per coordinate (registration noise)
    float pose_noise_deg = 2.f;      // random whole-body rotation about the feet, up to this
    float translation_noise_m = 0.01f;
    uint32_t seed = 1;
};

struct FixtureTrial {
    uint32_t subject = 0;
    std::string name;
    float type = 0;                  // s_t, the chest share of its breaths
    std::vector<float> amplitude;    // a per scan, litres on the template
};

struct FixtureTruth {
    std::vector<float> chest_field, stomach_field;  // dc, ds: vertex_count x 3 in template coordinates
    std::vector<FixtureTrial> trials;
    std::vector<float> subject_width, subject_height, subject_belly;
    std::vector<pneuma::baker::Sex> subject_sex;
};

class FixtureCorpus final : public pneuma::baker::ScanSource {
public:
    explicit FixtureCorpus(const FixtureOptions& options);
    const pneuma::baker::TemplateMesh& mesh() const override { return mesh_; }
    size_t scan_count() const override { return scans_.size(); }
    pneuma::baker::Status read(size_t index, pneuma::baker::Scan& out) override;

    const FixtureTruth& truth() const { return truth_; }
    // The trial and scan-within-trial of scan `index`.
    uint32_t trial_of(size_t index) const { return scans_[index].trial; }
    // Scan `index` with or without its pose and vertex noise (noise is reproducible per scan).
    void positions(size_t index, bool noise, std::vector<float>& out) const;
    // The subject's rest shape (no breathing, no noise).
    void rest_positions(uint32_t subject, std::vector<float>& out) const;
    // Writes the corpus directory (manifest.json, template.ply, scans/*.ply, and ground_truth.json
    // apart, which the learner never reads). Only scans with keep[index] (all when empty).
    pneuma::baker::Status write(const std::string& dir, const std::vector<bool>& keep = {}) const;

private:
    struct ScanRef {
        uint32_t trial, k;
    };
    FixtureOptions opt_;
    pneuma::baker::TemplateMesh mesh_;
    FixtureTruth truth_;
    std::vector<ScanRef> scans_;
    std::vector<float> belly_field_;
};

// A ScanSource over a subset of another source's scans (held-out tests).
class SubsetSource final : public pneuma::baker::ScanSource {
public:
    SubsetSource(pneuma::baker::ScanSource& base, std::vector<size_t> indices) : base_(base), idx_(std::move(indices)) {}
    const pneuma::baker::TemplateMesh& mesh() const override { return base_.mesh(); }
    size_t scan_count() const override { return idx_.size(); }
    pneuma::baker::Status read(size_t index, pneuma::baker::Scan& out) override { return base_.read(idx_[index], out); }

private:
    pneuma::baker::ScanSource& base_;
    std::vector<size_t> idx_;
};

// Rigid (rotation + translation) least-squares alignment of `a` onto `b` (Kabsch), then the RMS
// distance in metres. Both vertex_count x 3.
double aligned_rms(const std::vector<double>& a, const std::vector<float>& b);

}  // namespace pneuma_test
