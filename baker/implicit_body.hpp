// Internal: the procedural body as an implicit surface (negative inside), with its skeleton.
#pragma once

#include <array>

#include "pneuma/baker/body_template.hpp"

namespace pneuma::baker::detail {

class ImplicitBody {
public:
    ImplicitBody();
    // Approximate signed distance in metres (negative inside).
    double value(const Vec3& p) const;
    // Relative target edge length at p (finer on the head, hands and feet).
    double sizing(const Vec3& p) const;
    const std::array<Vec3, JOINT_COUNT>& joints() const { return joints_; }
    const BodyLandmarks& landmarks() const { return landmarks_; }
    Vec3 box_lo() const { return {-0.80, -0.02, -0.25}; }
    Vec3 box_hi() const { return {0.80, 1.80, 0.30}; }

private:
    double arm(const Vec3& p, double side) const;
    double leg(const Vec3& p, double side) const;
    double head(const Vec3& p) const;
    double torso(const Vec3& p) const;
    std::array<Vec3, JOINT_COUNT> joints_{};
    BodyLandmarks landmarks_;
};

}  // namespace pneuma::baker::detail
