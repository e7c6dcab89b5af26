// "Any template": a user's closed body mesh (OBJ or glTF/GLB) turned into a rigged template
// with the same structure as the default body (joints, landmarks, 19 parts, chest / stomach
// regions, skin weights), so synth and render work on a lab's own mesh.
//
// The mesh must be one body in an A-pose (arms away from the torso), Y up, facing +Z. Units
// are detected from the height (metres, decimetres, centimetres or millimetres) unless given.
// Joints are found automatically from the geometry: heights from ANSUR II / Winter ratios to
// stature (../shared/ANTHROPOMETRY.md sec. 1 and 4), positions from horizontal slices (legs,
// torso centre) and a principal-axis fit of each arm. Holes (eye sockets, an open mouth) are
// closed with centroid fans, appending vertices after the original ones, so the input's
// vertex order is kept.
#pragma once

#include <cstdint>
#include <string>

#include "pneuma/baker/body_template.hpp"
#include "pneuma/baker/status.hpp"

namespace pneuma::baker {

struct TemplateImportOptions {
    double unit_scale = 0;          // metres per file unit; 0 = detect from the height
    // OBJ: use only the faces of this group ("g NAME"); empty = a group named "body" if the
    // file has one (as MakeHuman's base mesh does, beside its helper geometry), else all.
    // Unreferenced vertices are dropped, keeping the order of the rest.
    std::string group;
    bool close_holes = true;
    // OBJ limits: inputs above these are refused with a message naming the file and line.
    uint64_t max_file_bytes = uint64_t(2) << 30;
    uint32_t max_vertices = 1u << 24;
    uint32_t max_triangles = 1u << 25;
};

// Reads an OBJ (v / f lines; polygons fanned into triangles; negative indices allowed).
Status read_obj_mesh(const std::string& path, const TemplateImportOptions& options, TriMesh& out);

// Normalises (units, feet on y = 0, centred on x = 0), closes holes, finds joints and
// landmarks, and rigs the mesh (rig_body). `name` is the file name.
Status rig_imported_mesh(TriMesh mesh, const TemplateImportOptions& options, const std::string& name, RiggedBody& out);

// Reads every triangle primitive of a glTF 2.0 file (.gltf with embedded or external buffers,
// or .glb, KHR_draco_mesh_compression included) into one mesh, through the character importer
// (import_character): positions in the file's frame and units, node transforms and skinning
// applied, the default scene, coincident vertices welded. Geometry only: materials and images
// are ignored. Errors and limits are the character importer's.
Status read_gltf_mesh(const std::string& path, TriMesh& out);

// read_obj_mesh (.obj) or read_gltf_mesh (.gltf, .glb), then rig_imported_mesh.
Status import_template(const std::string& path, const TemplateImportOptions& options, RiggedBody& out);

}  // namespace pneuma::baker
