// Internal: mesh extraction from an implicit surface (marching tetrahedra) and isotropic
// remeshing onto it (split / collapse / flip / tangential relaxation / projection, after
// Botsch & Kobbelt, "A remeshing approach to multiresolution modeling", SGP 2004).
#pragma once

#include <functional>

#include "pneuma/baker/mesh.hpp"

namespace pneuma::baker::detail {

using ScalarField = std::function<double(const Vec3&)>;

// Zero level set of `field` (negative inside) over the box [lo, hi] sampled every `cell`
// metres, as a closed, consistently outward-oriented 2-manifold (largest component only).
// The field must be positive on the box boundary.
TriMesh marching_tetrahedra(const ScalarField& field, Vec3 lo, Vec3 hi, double cell);

struct RemeshOptions {
    size_t target_vertices = 11000;
    size_t tolerance = 250;     // accept target +- tolerance
    int iterations = 8;
    ScalarField sizing;         // relative edge length (1 = nominal); empty = uniform
};

// Remeshes `mesh` in place onto the zero set of `field`, keeping it a closed oriented
// 2-manifold of the same genus, with about target_vertices vertices.
void isotropic_remesh(TriMesh& mesh, const ScalarField& field, const RemeshOptions& options);

// Moves p onto the zero set of field (a few Newton steps along the numerical gradient).
Vec3 project_to_surface(const ScalarField& field, Vec3 p);

}  // namespace pneuma::baker::detail
