// The ten Stanford bunny scans, fused and oriented by samples/bunny_scans.yaml, against the
// zippered reconstruction (tests/data/bunny_scans/bun_zipper_res2.ply, see tests/data/SOURCE.md):
// the points lie on its surface and their inward normals agree with its faces'.
#include <gtest/gtest.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/table_scene.hpp"
#include "geometry/triangle_mesh.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/config.hpp"
#include "pipeline/source.hpp"

namespace fcgrasp {
namespace {

const std::string kSamples = std::string(FCGRASP_SOURCE_DIR) + "/samples";
const std::string kReconstruction =
    std::string(FCGRASP_SOURCE_DIR) + "/tests/data/bunny_scans/bun_zipper_res2.ply";

TEST(ClosestOnTriangle, RegionsByHand) {
    const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    EXPECT_LT((closest_on_triangle({0.2, 0.3, 5}, a, b, c) - Eigen::Vector3d(0.2, 0.3, 0)).norm(),
              1e-15);
    EXPECT_EQ(closest_on_triangle({-1, -1, 0}, a, b, c), a);
    EXPECT_EQ(closest_on_triangle({2, -1, 1}, a, b, c), b);
    EXPECT_EQ(closest_on_triangle({0.5, -2, 0}, a, b, c), Eigen::Vector3d(0.5, 0, 0));
    EXPECT_TRUE(closest_on_triangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

// The reconstruction's surface: distance to, and inward normal of, the nearest face, among the
// faces around the k nearest vertices (an upper bound on the true distance).
class Reference {
  public:
    explicit Reference(const TriangleMesh& outward) : mesh_(outward) {
        cloud_.reset(new pcl::PointCloud<pcl::PointXYZ>);
        for (const Eigen::Vector3d& v : mesh_.vertices) {
            cloud_->push_back(pcl::PointXYZ(static_cast<float>(v.x()), static_cast<float>(v.y()),
                                            static_cast<float>(v.z())));
        }
        tree_.setInputCloud(cloud_);
        faces_of_.resize(mesh_.vertices.size());
        for (std::size_t f = 0; f < mesh_.faces.size(); ++f) {
            for (const std::uint32_t v : mesh_.faces[f]) faces_of_[v].push_back(f);
        }
    }

    struct Nearest {
        double distance = 0.0;
        Eigen::Vector3d inward = Eigen::Vector3d::Zero();
    };

    Nearest nearest(const Eigen::Vector3d& p) const {
        std::vector<int> ids;
        std::vector<float> d2;
        const pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()),
                              static_cast<float>(p.z()));
        tree_.nearestKSearch(q, 8, ids, d2);
        Nearest best;
        best.distance = std::numeric_limits<double>::infinity();
        for (const int id : ids) {
            for (const std::size_t f : faces_of_[static_cast<std::size_t>(id)]) {
                const Eigen::Vector3d& a = mesh_.vertices[mesh_.faces[f][0]];
                const Eigen::Vector3d& b = mesh_.vertices[mesh_.faces[f][1]];
                const Eigen::Vector3d& c = mesh_.vertices[mesh_.faces[f][2]];
                const double d = (closest_on_triangle(p, a, b, c) - p).norm();
                const Eigen::Vector3d n = (b - a).cross(c - a);
                if (d < best.distance && n.norm() > 0.0) {
                    best.distance = d;
                    best.inward = -n.normalized();
                }
            }
        }
        return best;
    }

  private:
    TriangleMesh mesh_;
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_;
    pcl::KdTreeFLANN<pcl::PointXYZ> tree_;
    std::vector<std::vector<std::size_t>> faces_of_;
};

struct Agreement {
    double median_mm = 0.0, p99_mm = 0.0, max_mm = 0.0;
    double within_2mm = 0.0;
    double normals_agree = 0.0;
};

Agreement compare(const Cloud& cloud, const Reference& reference) {
    std::vector<double> distances;
    std::size_t within = 0, agree = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Reference::Nearest near = reference.nearest(cloud.positions[i].cast<double>());
        distances.push_back(near.distance * 1000.0);
        within += near.distance < 0.002;
        agree += cloud.normals[i].cast<double>().dot(near.inward) > 0.0;
    }
    std::sort(distances.begin(), distances.end());
    Agreement a;
    const auto at = [&](double q) {
        return distances[static_cast<std::size_t>(q * static_cast<double>(distances.size() - 1))];
    };
    a.median_mm = at(0.5);
    a.p99_mm = at(0.99);
    a.max_mm = distances.back();
    a.within_2mm = static_cast<double>(within) / static_cast<double>(cloud.size());
    a.normals_agree = static_cast<double>(agree) / static_cast<double>(cloud.size());
    return a;
}

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// Measured (the configs as of this writing): see the test's output. Before issue 14's
// consistency step, samples/bunny_scans.yaml gave 98.70% of the normals agreeing with the
// nearest face's inward normal after orient_normals and the issue's setup 94.2%. Of the points
// that still disagree most are where the res2 reconstruction's nearest face belongs to the
// other of two close sheets (against the full-resolution reconstruction the same normals agree
// at 99.96%, scripts/bench_orient.py).
TEST(BunnyReconstruction, FusedOrientedScansAgreeWithTheZipperedMesh) {
    const TriangleMesh zipper = load_mesh(kReconstruction);
    // The reconstruction is open (holes in the base), so its outward side comes from
    // orient_faces_outward; its stored winding is consistent and already outward.
    const OrientedMesh outward = orient_faces_outward(zipper);
    std::cout << "reconstruction: " << zipper.faces.size() << " faces, " << outward.stats.components
              << " components (" << outward.stats.open_components << " open), "
              << outward.stats.boundary_edges << " boundary edges, "
              << outward.stats.non_manifold_edges << " non-manifold edges, "
              << outward.stats.flipped_faces << " faces flipped, signed volume "
              << zipper.signed_volume() << " m^3\n";
    EXPECT_GT(outward.stats.open_components, 0u);
    EXPECT_GT(outward.stats.boundary_edges, 0u);
    EXPECT_GT(zipper.signed_volume(), 0.0);
    EXPECT_LT(outward.stats.flipped_faces, zipper.faces.size() / 100);
    const Reference reference(outward.mesh);
    const Reference stored(zipper);  // the winding as stored, for comparison

    // samples/bunny_scans.yaml as it is (with outlier removal), and the issue's setup (voxel
    // 3 mm, k 20, no outlier removal, orient_normals with its defaults), stopping before the
    // grasp search.
    const std::string issue_setup =
        "source: { type: pcd, conf: ../tests/data/bunny_scans/bun_pcd.conf }\n"
        "stages:\n"
        "  - voxel_downsample: { leaf_size: 0.003 }\n"
        "  - estimate_normals: { k: 20 }\n"
        "  - orient_normals: {}\n";
    for (const auto& [setup, text] :
         {std::pair<std::string, std::string>{"samples/bunny_scans.yaml",
                                              read_text(kSamples + "/bunny_scans.yaml")},
          {"voxel 3 mm, k 20, no outlier removal", issue_setup}}) {
        SCOPED_TRACE(setup);
        const PipelineConfig config = parse_pipeline_config(text, kSamples);
        // As the runner does: one context for the run, seeded by the source, the stages in place.
        SourceResult source = load_source(config.source);
        Cloud cloud = std::move(source.cloud);
        PipelineContext context;
        context.depth_images = std::move(source.depth_images);
        Cloud oriented;
        for (const auto& stage : config.stages) {
            StageReport report;
            stage->run(cloud, context, report);
            if (stage->name() == "orient_normals") oriented = cloud;
        }
        ASSERT_GT(oriented.size(), 1000u);
        ASSERT_TRUE(oriented.has_normals());
        ASSERT_TRUE(oriented.normals_inward);
        ASSERT_TRUE(cloud.normals_inward);

        std::vector<std::pair<const char*, const Cloud*>> clouds = {{"oriented", &oriented}};
        if (cloud.size() != oriented.size()) clouds.emplace_back("sampled", &cloud);
        for (const auto& [name, points] : clouds) {
            SCOPED_TRACE(name);
            const Agreement a = compare(*points, reference);
            std::cout << setup << ", " << name << ": " << points->size()
                      << " points, distance to the reconstruction median " << a.median_mm
                      << " mm, 99% " << a.p99_mm << " mm, max " << a.max_mm << " mm, within 2 mm "
                      << 100.0 * a.within_2mm << "%; normals agreeing " << 100.0 * a.normals_agree
                      << "% (with the stored winding "
                      << 100.0 * compare(*points, stored).normals_agree << "%)\n";
            EXPECT_LT(a.median_mm, 0.25);
            EXPECT_LT(a.p99_mm, 2.0);
            // Without outlier removal a stray point 80 mm off is kept.
            if (setup == "samples/bunny_scans.yaml") {
                EXPECT_LT(a.max_mm, 5.0);
            }
            EXPECT_GE(a.within_2mm, 0.995);
            // Issue 14's aim: 99.5% inward with the default orient_normals parameters.
            EXPECT_GE(a.normals_agree, 0.995);
        }
    }
}

}  // namespace
}  // namespace fcgrasp
