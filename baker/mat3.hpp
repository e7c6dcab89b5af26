// Internal: a 3x3 matrix and rigid transforms for the shape space and the breathing pose.
#pragma once

#include <cmath>

#include "pneuma/baker/mesh.hpp"

namespace pneuma::baker::detail {

struct Mat3 {
    double m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    static Mat3 identity() {
        Mat3 r;
        r.m[0][0] = r.m[1][1] = r.m[2][2] = 1;
        return r;
    }
    Vec3 operator*(const Vec3& v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    Mat3 operator*(const Mat3& o) const {
        Mat3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) r.m[i][j] += m[i][k] * o.m[k][j];
        return r;
    }
    // this += s * a a^T
    void add_outer(const Vec3& a, double s) {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) m[i][j] += s * a[i] * a[j];
    }
};

// Rotation by `rad` about a unit axis (Rodrigues).
inline Mat3 rotation(const Vec3& axis, double rad) {
    const double c = std::cos(rad), s = std::sin(rad), t = 1 - c;
    const double x = axis.x, y = axis.y, z = axis.z;
    Mat3 r;
    r.m[0][0] = c + t * x * x;     r.m[0][1] = t * x * y - s * z; r.m[0][2] = t * x * z + s * y;
    r.m[1][0] = t * x * y + s * z; r.m[1][1] = c + t * y * y;     r.m[1][2] = t * y * z - s * x;
    r.m[2][0] = t * x * z - s * y; r.m[2][1] = t * y * z + s * x; r.m[2][2] = c + t * z * z;
    return r;
}

// p -> r p + t
struct Rigid {
    Mat3 r = Mat3::identity();
    Vec3 t{0, 0, 0};
    Vec3 apply(const Vec3& p) const { return r * p + t; }
    Rigid operator*(const Rigid& o) const { return {r * o.r, r * o.t + t}; }
};

}  // namespace pneuma::baker::detail
