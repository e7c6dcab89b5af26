// The --template argument of synth and render: the built-in body, or a user mesh.
#pragma once

#include <string>

#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/mesh_import.hpp"

namespace pneuma::tool {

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
