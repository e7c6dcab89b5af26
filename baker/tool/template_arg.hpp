// The --template option of synth and render: the built-in body, or a user mesh.
#pragma once

#include <string>

#include "command_line.hpp"
#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/mesh_import.hpp"

namespace pneuma::tool {

inline void add_template_option(CLI::App& app, std::string& path) {
    app.add_option("--template", path, "a closed A-pose body mesh to use instead of the built-in template (.obj, .gltf or .glb; "
                   "units detected)")
        ->type_name("MESH.glb")
        ->default_str("the built-in template");
}

// Empty path: the default template. Otherwise imports and rigs the mesh into `storage`.
inline baker::Status load_template_arg(const std::string& path, baker::RiggedBody& storage,
                                       const baker::RiggedBody*& out) {
    if (path.empty()) {
        out = &baker::default_template();
        return {};
    }
    if (baker::Status s = baker::import_template(path, baker::TemplateImportOptions{}, storage); !s) return s;
    out = &storage;
    return {};
}

}  // namespace pneuma::tool
