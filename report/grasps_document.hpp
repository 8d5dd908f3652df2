#pragma once
/// A `fcgrasp.grasps/1` document as the picture and the PLY read it: its checks and its grasps.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fcgrasp {

/// Checks that `doc` is a `fcgrasp.grasps/1` document: `grasps` an array; each grasp with 4
/// `indices` (integers >= 0), 4 finite `positions` and 4 finite non-zero `normals`, `epsilon` a
/// number or null, and `concurrency_point` absent, null or 3 finite numbers;
/// `parameters.half_angle_deg` in (0, 90) when there are grasps. Throws InputError(subject, ...).
void check_grasps_document(const nlohmann::json& doc, const std::string& subject);

/// Checks that the grasps of a checked document fit `positions`, the points they were planned on
/// (metres): every index below positions.size() and every contact within 1e-6 m of the point it
/// indexes. Throws InputError(subject, ...) naming the index or the point otherwise.
void check_grasps_points(const nlohmann::json& doc, const std::vector<Eigen::Vector3d>& positions,
                         const std::string& subject);

/// A grasp of a document, as read by read_grasps().
struct DocGrasp {
    /// The four contacts, metres, in finger order.
    std::array<Eigen::Vector3d, 4> positions;
    /// The contacts' normals, unit, pointing into the object.
    std::array<Eigen::Vector3d, 4> normals;
    /// The indices of the contacts in the points the grasps were planned on.
    std::array<std::uint64_t, 4> indices;
    /// Where the four lines of force meet, metres; absent when the document has none.
    std::optional<Eigen::Vector3d> concurrency;
    /// The grasp's quality; absent when the document has null.
    std::optional<double> epsilon;
    /// The exact test's equilibrium forces (`forces`), when the document has them.
    std::optional<std::array<Eigen::Vector3d, 4>> forces;
    /// Per contact, whether it lies on observed surface (`observed`, a completed view's grasps);
    /// absent when the document does not say (every contact observed).
    std::optional<std::array<bool, 4>> observed;
};

/// The grasps of a document that passed check_grasps_document(), in its order (best first).
std::vector<DocGrasp> read_grasps(const nlohmann::json& doc);

}  // namespace fcgrasp
