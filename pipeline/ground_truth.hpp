#pragma once
/// A run of one rendered single view measured against the mesh it was rendered from (issue 10):
/// how much of the completed surface lies on the object, how much of the object the points
/// cover, and whether the best grasps hold on the real object. Used by the completion tests and
/// `fcgrasp bench completion`.
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "geometry/cloud.hpp"
#include "geometry/render_depth.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/planner.hpp"

namespace fcgrasp {

struct CompletionTruthParams {
    double tolerance = 0.003;  ///< metres: "on the surface" and "covered" mean within this
    std::size_t top = 10;      ///< the grasps checked on the mesh: the first `top` of the ranking
    double half_angle_deg = 10.0;  ///< friction cone of the exact test on the mesh
    int cone_edges = 16;
    std::size_t surface_samples = 40000;  ///< area samples of the mesh for coverage
};

struct CompletionTruth {
    std::size_t seen = 0, inferred = 0;  ///< points of the cloud (observed field)
    double inferred_on_surface = 0.0;    ///< share of inferred points within tolerance of the mesh
    /// Share of the mesh's area within tolerance of a seen point, and of any point.
    double covered_before = 0.0, covered_after = 0.0;
    /// Of the first `top` grasps: each contact moved to its nearest point of the mesh, with the
    /// mesh's inward face normal there, then the exact force-closure test. `top_checked` is how
    /// many there were (fewer when fewer were written).
    std::size_t top_checked = 0, top_hold = 0, top_all_inferred = 0;
    double worst_contact_distance = 0.0;  ///< metres, over the checked contacts
};

/// `object` is the mesh in the clouds' frame, wound outward. `completed` is the cloud the
/// completion left (before `sample` thins it: its `observed` field, when present, tells the
/// inferred points), measured for the inferred points on the surface and the coverage; `sampled`
/// the points the grasps were planned on and `grasps` the ranked grasps (indices into it).
CompletionTruth measure_completion(const TriangleMesh& object, const Cloud& completed,
                                   const Cloud& sampled, const std::vector<PlannedGrasp>& grasps,
                                   const CompletionTruthParams& params = {});

/// One rendered single view of an object on a table, as a user with one depth camera has it.
struct SingleViewSetup {
    CameraIntrinsics intrinsics;  ///< 640 x 480, 525 px: a Kinect-like camera
    double distance = 0.45;       ///< metres from the object's vertical axis
    double camera_height = 0.35;  ///< metres above the table
    double azimuth_rad = 0.0;     ///< from +x towards +y, about the object's axis
    double noise_m = 0.0;         ///< Gaussian depth noise (sigma, metres), seeded
    std::uint64_t noise_seed = 1;
    bool complete = true;  ///< the default pipeline's complete_symmetry (--no-complete)
    /// Overrides of the default pipeline (`--set KEY=VALUE`), e.g. grasp.time_budget_s=2.
    std::vector<std::string> overrides;
    std::string scratch_dir;  ///< where the depth image and the run's outputs go
};

struct SingleViewRun {
    CompletionTruth truth;
    std::string symmetry;       ///< complete_symmetry's `symmetry` note, or "" when none
    std::string reason;         ///< why no grasp was written, when none was
    double completion_s = 0.0;  ///< complete_symmetry's seconds
    double total_s = 0.0;       ///< the whole run
    std::size_t points = 0;     ///< after the stages
    std::size_t grasps_written = 0;
    std::size_t pixels_with_depth = 0;
};

/// Stands `object` (its own frame, metres, +z up, wound outward) on a table, renders the view
/// (geometry/table_scene.hpp: camera looking at the object's mid-height), writes it as a 16-bit
/// millimetre PNG with its intrinsics into scratch_dir, runs the default pipeline of
/// `fcgrasp run DEPTH.png --intrinsics K.json` on it (in-process) and measures the result against
/// the object moved into the camera's frame.
SingleViewRun run_single_view(const TriangleMesh& object, const SingleViewSetup& setup,
                              const CompletionTruthParams& params = {});

}  // namespace fcgrasp
