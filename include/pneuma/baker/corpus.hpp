// Reading a corpus directory as a ScanSource for the learner (docs/learn.md, "The corpus
// directory"). This is the corpus format contract shared with the synthetic corpus generator
// (issue 3) and any lab with real registered scans; this file is the only code that knows the
// directory layout. The learner itself sees only ScanSource (learn.hpp).
//
// manifest.json (in the corpus directory):
//   {"template": "template.ply",                    // PLY with vertices and triangles
//    "parts": {"names": ["pelvis", ...],             // part names (19 in the paper)
//              "triangle_labels": [0, 0, 3, ...]},   // part index per template triangle
//    "regions": [0, 1, 2, ...],                      // per triangle: 0 none, 1 chest, 2 stomach
//    "anchor": [12, 13, ...],                        // optional: vertices held by the Poisson solve
//    "scans": [{"file": "scans/s01_000.ply", "subject": "s01", "sex": "male", "trial": "normal"}, ...]}
// Scan files are PLY meshes (binary little-endian or ASCII) in the template's vertex order
// (faces optional, ignored). Paths are relative to the manifest's directory. A generator's
// ground truth (ground_truth.json beside the manifest) is never read.
#pragma once

#include <memory>
#include <string>

#include "pneuma/baker/learn.hpp"

namespace pneuma::baker {

// Opens the corpus at `path` (a directory holding manifest.json, or the manifest itself).
// Reads the template and the scan list now; scans are read one at a time by the source.
Status open_corpus(const std::string& path, std::unique_ptr<ScanSource>& out);

// Writes a corpus in the layout open_corpus reads (used by tests and tools). Scans are
// written by write_corpus_scan, the manifest last.
struct CorpusEntry {
    std::string file, subject, trial;
    Sex sex = Sex::male;
};
Status write_corpus_manifest(const std::string& dir, const TemplateMesh& mesh, const std::vector<CorpusEntry>& scans);

}  // namespace pneuma::baker
