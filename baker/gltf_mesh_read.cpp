// Geometry-only glTF 2.0 reader for user templates (see mesh_import.hpp), on top of the
// character importer (tinygltf, with Draco): positions and triangles of every primitive in the
// scene, node transforms and skinning applied, in the file's frame and units, and vertices at
// identical positions welded (exporters split vertices at UV and normal seams, which would open
// the surface). Every bounds and limit check is the character importer's.
#include <array>
#include <map>

#include "pneuma/baker/character.hpp"
#include "pneuma/baker/mesh_import.hpp"

namespace pneuma::baker {

Status read_gltf_mesh(const std::string& path, TriMesh& out) {
    // The file's own frame: units and axes given, so normalisation is the identity and
    // rig_imported_mesh does its own.
    ImportOptions o;
    o.unit_scale = 1.0;
    o.up = Axis::PosY;
    o.forward = Axis::PosZ;
    Character c;
    if (Status s = import_character(path, o, c); !s) return s;
    out.positions.clear();
    out.triangles.clear();
    std::map<std::array<float, 3>, uint32_t> weld;
    std::vector<uint32_t> map(c.vertex_count());
    for (uint32_t v = 0; v < c.vertex_count(); ++v) {
        const std::array<float, 3> p{c.positions[3 * v], c.positions[3 * v + 1], c.positions[3 * v + 2]};
        auto [it, inserted] = weld.insert({p, (uint32_t)out.positions.size()});
        if (inserted) out.positions.push_back(Vec3{p[0], p[1], p[2]});
        map[v] = it->second;
    }
    for (size_t t = 0; t + 2 < c.indices.size(); t += 3) {
        const Triangle tri{map[c.indices[t]], map[c.indices[t + 1]], map[c.indices[t + 2]]};
        if (tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2]) out.triangles.push_back(tri);
    }
    if (out.triangles.empty()) return Status::error(path + ": no triangles left after welding coincident vertices");
    return {};
}

}  // namespace pneuma::baker
