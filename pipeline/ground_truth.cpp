#include "pipeline/ground_truth.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "geometry/knn_tree.hpp"
#include "geometry/table_scene.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "io/grasp_json.hpp"
#include "pipeline/config.hpp"
#include "pipeline/default_config.hpp"
#include "pipeline/runner.hpp"

namespace fcgrasp {

CompletionTruth measure_completion(const TriangleMesh& object, const Cloud& cloud,
                                   const Cloud& sampled, const std::vector<PlannedGrasp>& grasps,
                                   const CompletionTruthParams& params) {
    CompletionTruth m;
    MeshSampleParams sp;
    sp.count = params.surface_samples;
    const SurfacePoints surface = sample_mesh_surface(object, sp);
    const KnnTree on_surface(to_float(surface.positions));
    const float tol = static_cast<float>(params.tolerance);
    const std::vector<float>* observed = cloud.field("observed");
    const auto is_seen = [&](std::size_t i) {
        return observed == nullptr || (*observed)[i] > 0.5f;
    };
    std::vector<Eigen::Vector3f> seen;
    std::vector<KnnTree::Neighbour> found;
    std::size_t near = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (is_seen(i)) {
            seen.push_back(cloud.positions[i]);
            ++m.seen;
            continue;
        }
        ++m.inferred;
        on_surface.nearest_sorted(cloud.positions[i], 1, found);
        near += std::sqrt(found[0].first) <= tol;
    }
    m.inferred_on_surface = m.inferred ? static_cast<double>(near) / m.inferred : 0.0;
    const auto covered = [&](const std::vector<Eigen::Vector3f>& points) {
        if (points.empty()) return 0.0;
        const KnnTree tree(points);
        std::size_t hit = 0;
        for (const Eigen::Vector3d& p : surface.positions) {
            tree.nearest_sorted(p.cast<float>(), 1, found);
            hit += std::sqrt(found[0].first) <= tol;
        }
        return static_cast<double>(hit) / static_cast<double>(surface.size());
    };
    m.covered_before = covered(seen);
    m.covered_after = covered(cloud.positions);

    const std::vector<float>* sampled_observed = sampled.field("observed");
    ForceClosureParams fc;
    fc.half_angle_deg = params.half_angle_deg;
    fc.cone_edges = params.cone_edges;
    for (std::size_t k = 0; k < grasps.size() && k < params.top; ++k) {
        std::array<Eigen::Vector3d, 4> x, n;
        int inferred = 0;
        for (int c = 0; c < 4; ++c) {
            const std::uint32_t i = grasps[k].indices[c];
            const MeshPoint q = nearest_on_mesh(object, sampled.positions[i].cast<double>());
            x[c] = q.position;
            n[c] = q.inward_normal;
            m.worst_contact_distance = std::max(m.worst_contact_distance, q.distance);
            inferred += sampled_observed && (*sampled_observed)[i] < 0.5f ? 1 : 0;
        }
        ++m.top_checked;
        m.top_hold += test_force_closure(x, n, WrenchFrame{}, fc).force_closure ? 1 : 0;
        m.top_all_inferred += inferred == 4 ? 1 : 0;
    }
    return m;
}

SingleViewRun run_single_view(const TriangleMesh& object, const SingleViewSetup& setup,
                              const CompletionTruthParams& params) {
    namespace fs = std::filesystem;
    const TableScene scene = stand_on_table(object);
    const Eigen::Isometry3d T_world_camera =
        table_cameras(1, setup.distance, setup.camera_height, scene.height / 2.0, setup.azimuth_rad)
            .front();
    const CameraIntrinsics& k = setup.intrinsics;
    const std::vector<float> z = render_depth(scene.with_table, k, T_world_camera);
    std::mt19937_64 rng(setup.noise_seed);
    std::normal_distribution<double> noise(0.0, setup.noise_m);
    cv::Mat image(static_cast<int>(k.height), static_cast<int>(k.width), CV_16UC1, cv::Scalar(0));
    SingleViewRun out;
    for (std::uint32_t v = 0; v < k.height; ++v)
        for (std::uint32_t u = 0; u < k.width; ++u) {
            double d = z[v * k.width + u];
            if (!(d > 0.0)) continue;
            if (setup.noise_m > 0.0) d += noise(rng);
            image.at<std::uint16_t>(static_cast<int>(v), static_cast<int>(u)) =
                static_cast<std::uint16_t>(std::clamp(std::lround(d * 1000.0), 1L, 65535L));
            ++out.pixels_with_depth;
        }
    const fs::path dir(setup.scratch_dir);
    std::error_code ec;
    fs::create_directories(dir, ec);
    const std::string png = (dir / "depth.png").string(),
                      intrinsics = (dir / "intrinsics.json").string();
    if (!cv::imwrite(png, image)) throw InputError(png, "cannot write the depth image");
    {
        std::ofstream json(intrinsics);
        json << "{\"fx\": " << k.fx << ", \"fy\": " << k.fy << ", \"cx\": " << k.cx
             << ", \"cy\": " << k.cy << ", \"width\": " << k.width << ", \"height\": " << k.height
             << "}\n";
        if (!json) throw InputError(intrinsics, "cannot write the intrinsics");
    }
    DefaultPipelineOptions defaults;
    defaults.intrinsics = intrinsics;
    defaults.complete = setup.complete;
    defaults.output_dir = (dir / "out").string();
    const DefaultPipeline pipeline = default_pipeline(png, defaults);
    const PipelineConfig config =
        parse_pipeline_config(pipeline.yaml, dir.string(), setup.overrides);
    RunOptions options;
    options.output_dir = (dir / "out").string();
    // The completed cloud, before `sample` thins it (the stages are deterministic: the same cloud
    // as in the run below).
    RunOptions until = options;
    until.output_dir = (dir / "completed").string();
    until.grasp = false;
    until.until = setup.complete ? "complete_symmetry" : "orient_normals";
    const Cloud completed = run_pipeline(config, until).cloud;
    const RunResult result = run_pipeline(config, options);

    // The object in the camera frame: the frame of a depth image without a pose.
    TriangleMesh in_camera = scene.object;
    const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
    for (Eigen::Vector3d& p : in_camera.vertices) p = T_camera_world * p;
    static const std::vector<PlannedGrasp> none;
    const std::vector<PlannedGrasp>& grasps = result.grasps ? result.grasps->grasps : none;
    out.truth = measure_completion(in_camera, completed, result.cloud, grasps, params);
    out.points = result.cloud.size();
    out.grasps_written = grasps.size();
    out.total_s = result.total_seconds;
    for (const StageRecord& rec : result.stages) {
        if (rec.name != "complete_symmetry") continue;
        out.completion_s = rec.seconds;
        for (const auto& [key, text] : rec.report.notes)
            if (key == "symmetry") out.symmetry = text;
    }
    if (grasps.empty()) {
        const nlohmann::json doc = read_json((dir / "out" / "grasps.json").string());
        if (doc.contains("reason") && doc["reason"].is_string()) out.reason = doc["reason"];
    }
    return out;
}

}  // namespace fcgrasp
