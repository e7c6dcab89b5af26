// The training report of `pneuma-bake learn` (paper section 5): JSON, a readable summary and
// the plots of figures 10-12 as SVG.
#pragma once

#include <string>

#include "pneuma/baker/learn.hpp"

namespace pneuma::baker {

// The training statistics stored in the model's META section: counts, variance explained per
// component, per-trial types, bins, pose correlations, gender differences, warnings. Contains
// nothing that varies between runs (no timings), so the model bytes stay reproducible.
std::string training_metadata_json(const LearnReport& report, const LearnOptions& options);

// A readable summary (plain text, a few dozen lines).
std::string training_summary(const LearnReport& report, const LearnedModel& model);

// Writes into directory `dir` (created if needed), each file crash-safely:
//   report.json        everything in the report, timings and the per-scan table included
//   summary.txt        training_summary
//   fig10_coefficient_vs_volume.svg   b_1 against v per trial, with the eq. 7 lines
//   fig11_slopes_per_type.svg         aggregate linear model of b_1 per type bin
//   fig12_weight_functions.svg        w_1..w_4 (s, v) against v for each knot of s
//   variance_explained.svg            per component and cumulative
Status write_training_report(const LearnReport& report, const LearnedModel& model, const std::string& dir);

// Writes the list of unusable scans (check_scans) as JSON to `path` ({"bad_scans": [{index,
// file, reason}, ...]}), creating its directory; crash-safe.
Status write_bad_scans(const std::vector<BadScan>& bad, const std::string& path);

}  // namespace pneuma::baker
