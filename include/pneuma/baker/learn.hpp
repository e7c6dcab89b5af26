// Learning the breathing model from registered scans (paper sections 3.1, 4, 5 and 6):
// `pneuma-bake learn`. The learner reads scans one at a time through ScanSource, so a corpus
// never has to sit in memory as meshes; see docs/learn.md for the pipeline and its costs.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pneuma/baker/model_file.hpp"
#include "pneuma/baker/status.hpp"
#include "pneuma/baker/template_mesh.hpp"

namespace pneuma::baker {

enum class Sex : uint8_t { male = 0, female = 1 };

// One registered scan: vertex positions in the template's topology (same vertex order).
struct Scan {
    std::string subject;  // subject id; scans of one subject share it
    Sex sex = Sex::male;
    std::string trial;    // trial name ("normal", "chest", "stomach", ...); (subject, trial) is a trial
    std::vector<float> vertices;  // template vertex_count x 3, metres
};

// The learner's input: the template and the scans, read one at a time, in index order.
// Implementations: the corpus directory reader (corpus.hpp) and the tests' generator.
class ScanSource {
public:
    virtual ~ScanSource() = default;
    virtual const TemplateMesh& mesh() const = 0;
    virtual size_t scan_count() const = 0;
    // Reads scan `index` (< scan_count) into `out`, reusing its storage.
    virtual Status read(size_t index, Scan& out) = 0;
    // What a report calls scan `index`: its file for a corpus directory.
    virtual std::string scan_name(size_t index) const { return "scan " + std::to_string(index); }
};

// A scan the learner cannot use, and why (docs/reliability.md, "Partly unreadable corpora").
struct BadScan {
    size_t index = 0;
    std::string file;    // ScanSource::scan_name
    std::string reason;  // e.g. "cannot open: No such file or directory", "NaN coordinate (vertex 12)"
};

// Reads every scan of `source` once, one at a time (memory: one scan), and lists those that
// learn_model would stop on: unreadable or damaged files, a vertex count other than the
// template's, non-finite coordinates, an empty subject. Progress reports the fraction read
// ("checking scans"). Fails only when cancelled.
Status check_scans(ScanSource& source, const Progress& progress, std::vector<BadScan>& bad);

// The scans of `base` without the `bad` ones, in the same order (`base` must outlive it).
class ScanSubset final : public ScanSource {
public:
    ScanSubset(ScanSource& base, const std::vector<BadScan>& bad);
    const TemplateMesh& mesh() const override { return base_.mesh(); }
    size_t scan_count() const override { return keep_.size(); }
    Status read(size_t index, Scan& out) override;
    std::string scan_name(size_t index) const override;

private:
    ScanSource& base_;
    std::vector<size_t> keep_;
};

struct LearnOptions {
    uint32_t components = 20;      // M (the paper keeps 20)
    float beta = 0.05f;            // eq. 5 smoothness, relative to the mean squared template edge
    uint32_t pose_components = 4;  // N (paper 4)
    float pose_min_correlation = 0.3f;  // keep pose components with |corr(p_n, v)| >= this
    uint32_t type_bins = 10;       // paper: 10 bins of 10%
    uint32_t min_trials_per_bin = 2;  // fewer: bin flagged sparse
    uint32_t min_scans_per_trial = 3; // fewer, or no volume spread: trial not used
    uint32_t threads = 2;          // worker threads for the per-scan solves and the Gram matrix
    // The shape matrix S (36 x triangles x scans bytes) stays in memory up to this size; above it,
    // it lives in an unlinked temporary file in spill_directory (empty: the system's temporary
    // directory) mapped into memory, and the operating system pages it.
    uint64_t max_memory_bytes = uint64_t(6) << 30;
    std::string spill_directory;
    bool keep_scan_table = true;   // keep per-scan (v, b_1..b_4) in the report for figure 10
    // Components 1-2 span the chest and stomach directions fitted to the trials' slopes and
    // types, the rest are the principal components of what lies off that plane (docs/learn.md,
    // "Components 1-2"). false: plain PCA for all M (the paper's section 5.1 as written).
    bool chest_stomach_plane = true;
};

// How components 1-2 were chosen (LearnOptions::chest_stomach_plane).
struct PlaneReport {
    bool applied = false;
    std::string note;                  // why not, when not applied
    uint32_t trials = 0;               // trials whose slopes fitted the plane
    float type_min = 0, type_max = 0;  // their types
    float chest_stomach_angle_deg = 0; // between the fitted chest and stomach directions
    float pca_angle_deg = 0;           // largest principal angle between the plane and PCA components 1-2
    float pca_variance_explained = 0;  // of PCA components 1-2 together
    float variance_explained = 0;      // of the plane (components 1-2) together
};

// What learning found, for the training report (JSON, summary, figures 10-12).
struct TrialReport {
    std::string subject, trial;
    Sex sex = Sex::male;
    uint32_t scans = 0;
    bool used = false;        // had enough scans and volume spread for eq. 7
    std::string note;         // why not, when not used
    float v_min = 0, v_max = 0;
    float type = 0;           // s: chest share of the predicted change, maximum exhale to maximum inhale
    float type_raw = 0;       // before clamping to [0, 1]
    float chest_dv_l = 0, stomach_dv_l = 0;  // region volume changes, maximum exhale to maximum inhale
    uint32_t bin = 0;
    std::vector<float> w;     // eq. 7: 2 x M, row 0 intercept, row 1 slope
    float r2_first = 0;       // R^2 of the linear fit of b_1
};

struct ScanRow {
    uint32_t trial = 0;       // index into LearnReport::trials
    float v = 0;              // litres relative to the subject's mean mesh
    std::array<float, 4> b{}; // first four breathing coefficients
    std::array<float, 4> p{}; // first four pose coefficients
};

struct LearnReport {
    uint32_t subjects = 0, scans = 0, vertices = 0, triangles = 0, parts = 0;
    std::array<uint32_t, 2> subjects_by_sex{};
    std::vector<double> eigenvalues;      // breathing PCA, all computed (up to components)
    std::vector<double> component_variance;  // of the model's components (= eigenvalues without the plane)
    double total_variance = 0;
    std::vector<TrialReport> trials;
    std::vector<ScanRow> scan_rows;
    std::vector<pn_model_type_bin> bins;
    std::vector<std::string> warnings;    // sparse/empty bins, unusable trials, dropped components
    // Breathing components whose variance rises clearly above the scan-noise floor (the median
    // eigenvalue of the within-subject residuals: noise spreads evenly over all directions).
    uint32_t signal_components = 0;
    PlaneReport plane;
    // Why the model is too weak to be trusted (also in `warnings`, prefixed "WEAK MODEL:"):
    // few subjects or usable trials, types poorly covered, no component above the noise.
    std::vector<std::string> weaknesses;
    // pose
    std::vector<double> pose_eigenvalues;
    std::vector<double> pose_correlation;
    std::vector<bool> pose_kept;
    std::array<std::vector<double>, 2> pose_regression;  // per gender: 2 x N (intercept, slope)
    std::array<double, 2> pose_degrees_per_litre{};      // |E(g, 1) - E(g, 0)| largest part, degrees
    std::array<double, 2> mean_type_by_sex{};
    std::array<double, 2> mean_volume_range_by_sex{};
    // timings, seconds
    double seconds_scans = 0, seconds_pca = 0, seconds_model = 0, seconds_total = 0;
    uint64_t s_matrix_bytes = 0;
    bool s_matrix_spilled = false;  // the shape matrix was in a mapped temporary file
    uint64_t factor_nonzeros = 0;
    // Scans left out by `pneuma-bake learn --skip-bad` (check_scans), written to the report.
    std::vector<BadScan> skipped_scans;
    double seconds_check = 0;
};

// Learns the model from every scan of `source`. Progress reports fractions in [0, 1] with the
// stage name; cancelling fails with "cancelled". Deterministic: the same scans in the same
// order give the same model bytes, whatever `threads`.
Status learn_model(ScanSource& source, const LearnOptions& options, const Progress& progress, LearnedModel& model,
                   LearnReport* report = nullptr);

// ---- The per-scan stages, public for tests and tools --------------------------------

// One scan's decomposition (section 4.2): part rotations, shape gradients S, volume.
struct ScanFit {
    std::vector<float> pose;   // part_count x 3 axis-angle (rotation of the part from the template)
    std::vector<float> shape;  // triangle_count x 9: S_t, 3x3 row-major, in the part's frame
    double volume_l = 0;
};

// Eq. 5 for one template: the system matrix depends only on the template and beta, so it is
// factored once here; each scan is then a back-substitution with three right-hand sides
// (the rows of S decouple). Thread-safe after construction.
class ShapeFitter {
public:
    ShapeFitter();
    ~ShapeFitter();
    ShapeFitter(const ShapeFitter&) = delete;
    ShapeFitter& operator=(const ShapeFitter&) = delete;

    Status init(const TemplateMesh& mesh, float beta);
    // Fits `count` scans (vertex arrays of vertex_count x 3) in one pass over the factor.
    void fit(const float* const* scans, size_t count, ScanFit* out) const;
    void fit(const float* scan, ScanFit& out) const { fit(&scan, 1, &out); }
    uint64_t factor_nonzeros() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Least-squares rotation of each part from the template to `positions` (Kabsch), as axis-angle
// (part_count x 3 into `pose`).
void part_rotations(const TemplateMesh& mesh, const float* positions, float* pose);

}  // namespace pneuma::baker
