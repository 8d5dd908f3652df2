#include "grasp/wrenches.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

#include "grasp/error.hpp"

namespace fcgrasp::detail {
namespace {

// Tangent direction for the cone edges of contact `i`. It is taken from the grasp itself (the
// direction to the first other contact that is not nearly along the normal) rather than from a
// fixed axis, so the linearized cones - and hence the rank, the margin and ε - are invariant under
// rigid motions and uniform scaling of the grasp.
Eigen::Vector3d tangent_of(const std::array<Eigen::Vector3d, 4>& positions, int i,
                           const Eigen::Vector3d& n) {
    for (int k = 1; k < kContacts; ++k) {
        const Eigen::Vector3d d = positions[(i + k) % kContacts] - positions[i];
        const Eigen::Vector3d t = d - d.dot(n) * n;
        const double tn = t.norm();
        if (tn > 0.2 * d.norm()) return t / tn;
    }
    int axis = 0;
    n.cwiseAbs().minCoeff(&axis);
    return n.cross(Eigen::Vector3d::Unit(axis)).normalized();
}

}  // namespace

std::string format_value(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

void validate_cones(double half_angle_deg, int cone_edges) {
    if (!(half_angle_deg > 0.0 && half_angle_deg < 90.0)) {
        throw InputError("half_angle_deg",
                         "= " + format_value(half_angle_deg) + " must be in (0, 90)");
    }
    if (cone_edges < 3) {
        throw InputError("cone_edges", "= " + std::to_string(cone_edges) + " must be >= 3");
    }
}

void build_wrenches(const std::array<Eigen::Vector3d, 4>& positions,
                    const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                    double half_angle_deg, int edges, double* out) {
    if (!(frame.length > 0.0) || !std::isfinite(frame.length)) {
        throw InputError("frame", "length = " + format_value(frame.length) + " must be > 0");
    }
    const double theta = half_angle_deg * kPi / 180.0;
    const double ct = std::cos(theta);
    const double st = std::sin(theta);
    const double inv_length = 1.0 / frame.length;
    std::array<Eigen::Vector3d, kContacts> axial;
    std::array<Eigen::Vector3d, kContacts> t1;
    std::array<Eigen::Vector3d, kContacts> t2;
    std::array<Eigen::Vector3d, kContacts> arm;
    for (int i = 0; i < kContacts; ++i) {
        const double nn = normals[i].norm();
        if (!(nn > 0.0) || !std::isfinite(nn)) {
            throw InputError("normals", "contact " + std::to_string(i) + " has no direction");
        }
        const Eigen::Vector3d n = normals[i] / nn;
        const Eigen::Vector3d t = tangent_of(positions, i, n);
        axial[i] = ct * n;
        t1[i] = st * t;
        t2[i] = st * n.cross(t);
        arm[i] = (positions[i] - frame.center) * inv_length;
    }
    for (int k = 0; k < edges; ++k) {
        const double phi = 2.0 * kPi * k / edges;
        const double c = std::cos(phi);
        const double s = std::sin(phi);
        for (int i = 0; i < kContacts; ++i) {
            const Eigen::Vector3d f = axial[i] + c * t1[i] + s * t2[i];
            const Eigen::Vector3d tau = arm[i].cross(f);
            double* w = out + kDim * (i * edges + k);
            w[0] = f.x();
            w[1] = f.y();
            w[2] = f.z();
            w[3] = tau.x();
            w[4] = tau.y();
            w[5] = tau.z();
        }
    }
}

}  // namespace fcgrasp::detail
