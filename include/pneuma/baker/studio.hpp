// The breath studio (`pneuma-bake studio`, issue 15): a self-contained folder with a web page in
// which an animator edits a character's breathing (the paper's section 7.1) on the real runtime
// compiled to WebAssembly: the character with its own animation, chest share, amplitude, rate,
// inhale:exhale ratio and pose intensity sliders, a keyframe timeline for v(t) and s(t),
// recordings (CSV through the importer of `pneuma-bake clip`, or .pnc), a |delta| heat map, and
// export of the edited trajectory as a .pnc. The page itself is docs/studio.md.
#pragma once

#include <string>
#include <vector>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct StudioOptions {
    std::string asset;      // .pnb baked for `character`
    std::string character;  // the glTF / GLB the asset was baked from (its flattened vertex order)
    std::string clip;       // optional .pnc the page starts with
    std::string out;        // folder to write (created; files in it are replaced one by one)
    // The page and the WebAssembly modules: share/pneuma/studio beside pneuma-bake's bin/
    // (built by PNEUMA_BUILD_WASM). The files in kStudioPageFiles must be there.
    std::string page_dir;
    // Where the page finds three.js (an npm package folder, relative to `out`):
    // scripts/demo-view.sh installs it into ./node_modules.
    std::string three_path = "./node_modules/three";
    ImportOptions import;   // as given to the bake (units and axes decide how deltas map onto the mesh)
};

// The files of the page and its modules that write_studio copies from page_dir.
extern const char* const kStudioPageFiles[];

struct StudioResult {
    std::vector<std::string> written;  // relative to out
    std::vector<std::string> notes;    // what the page will not show (no pose joints, ...)
};

// Checks that the asset, character and clip belong together (vertex counts, glTF, loadable),
// then writes out/: the page, the modules, the asset, character (and clip), and studio.json +
// studio_maps.bin, which tell the page how the asset's flattened vertices map onto each glTF
// primitive and how a delta in the asset's normalised frame (metres, Y up, +Z forward) maps into
// that primitive's mesh space (positions and normals; skinned primitives: the bind pose, before
// skinning). Every file is written through write_file_atomic.
Status write_studio(const StudioOptions& options, StudioResult& result);

}  // namespace pneuma::baker
