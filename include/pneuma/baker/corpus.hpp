// Reading a corpus directory as a ScanSource for the learner.
//
// ADAPTER, to be aligned with the synthetic corpus generator's on-disk format (issue 3) when
// the branches merge: this reads a minimal manifest and is the only code that knows the
// directory layout. The learner itself sees only ScanSource (learn.hpp).
//
// manifest.json (in the corpus directory):
//   {"template": "template.ply",                    // PLY with vertices and triangles
//    "parts": {"names": ["pelvis", ...],             // part names (19 in the paper)
//              "triangle_labels": [0, 0, 3, ...]},   // part index per template triangle
//    "regions": [0, 1, 2, ...],                      // per triangle: 0 none, 1 chest, 2 stomach
//    "anchor": [12, 13, ...],                        // optional: vertices held by the Poisson solve
//    "scans": [{"file": "scans/s01_000.ply", "subject": "s01", "sex": "male", "trial": "normal"}, ...]}
// Scan files are PLY meshes in the template's vertex order (faces optional, ignored).
// Ground truth, if a generator writes any, is never read.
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
