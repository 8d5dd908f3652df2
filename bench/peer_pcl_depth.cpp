// peer_pcl_depth: the depth-frame steps of samples/kinect_depth.yaml written plainly with PCL, as a
// speed peer for `fcgrasp run` / `fcgrasp bench pipeline` (scripts/bench_depth_peers.sh).
//
//   peer_pcl_depth DEPTH.tiff [--fx 525] [--fy 525] [--cx 320] [--cy 240] [--depth-scale 0.001]
//                  [--min 0.3] [--max 1.5] [--runs 1]
//   peer_pcl_depth DEPTH.tiff --write-png DEPTH.png
//
// Each run reads the image, back-projects it (pinhole, z = d * depth_scale along the optical
// axis, zero pixels skipped), then PassThrough on z, RANSAC plane + ExtractIndices (removed),
// VoxelGrid, EuclideanClusterExtraction (largest kept) and NormalEstimationOMP (k nearest,
// viewpoint at the camera origin). One JSON line per run on stdout: seconds and points after
// each step, the total and the process's peak resident memory so far. The first run of a fresh
// process is cold; later runs are warm. --write-png only copies the image losslessly to a 16-bit
// PNG (for Open3D's reader, which takes no TIFF) and exits.
#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/passthrough.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

/// Settings of one run; defaults are those of samples/kinect_depth.yaml.
struct Options {
    std::string depth_path;             ///< 16-bit depth image (TIFF, PNG), one reading per pixel
    double fx = 525.0;                  ///< focal length along x (pixels)
    double fy = 525.0;                  ///< focal length along y (pixels)
    double cx = 320.0;                  ///< principal point x (pixels)
    double cy = 240.0;                  ///< principal point y (pixels)
    double depth_scale = 0.001;         ///< metres per depth unit
    double min_z_m = 0.3;               ///< PassThrough: nearest z kept (m)
    double max_z_m = 1.5;               ///< PassThrough: farthest z kept (m)
    double plane_distance_m = 0.01;     ///< RANSAC inlier distance (m)
    int plane_iterations = 1000;        ///< RANSAC iterations
    double leaf_size_m = 0.004;         ///< VoxelGrid leaf (m)
    double cluster_tolerance_m = 0.02;  ///< EuclideanClusterExtraction tolerance (m)
    int normal_k = 20;                  ///< neighbours per normal
    int runs = 1;                       ///< runs in this process (the first is cold)
    std::string write_png;              ///< if set: only copy the image to this PNG
};

/// One step's name, seconds and points after it.
struct Step {
    std::string name;
    double seconds;
    std::size_t points;
};

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

double parse_number(const std::string& flag, const char* text) {
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end != '\0')
        throw std::invalid_argument(flag + ": '" + text + "' is not a number");
    return v;
}

Options parse_options(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a.rfind("--", 0) != 0) {
            if (!o.depth_path.empty())
                throw std::invalid_argument("one depth image expected, got '" + o.depth_path +
                                            "' and '" + a + "'");
            o.depth_path = a;
            continue;
        }
        if (i + 1 >= argc) throw std::invalid_argument(a + ": a value is required");
        if (a == "--write-png") {
            o.write_png = argv[++i];
            continue;
        }
        const double v = parse_number(a, argv[++i]);
        if (a == "--fx")
            o.fx = v;
        else if (a == "--fy")
            o.fy = v;
        else if (a == "--cx")
            o.cx = v;
        else if (a == "--cy")
            o.cy = v;
        else if (a == "--depth-scale")
            o.depth_scale = v;
        else if (a == "--min")
            o.min_z_m = v;
        else if (a == "--max")
            o.max_z_m = v;
        else if (a == "--runs") {
            o.runs = static_cast<int>(v);
            if (o.runs != v)
                throw std::invalid_argument("--runs = " + std::string(argv[i]) +
                                            " must be a whole number");
        } else
            throw std::invalid_argument("unknown option '" + a + "'");
    }
    if (o.depth_path.empty()) throw std::invalid_argument("a depth image argument is required");
    if (o.fx <= 0 || o.fy <= 0) throw std::invalid_argument("--fx and --fy must be > 0");
    if (o.depth_scale <= 0)
        throw std::invalid_argument("--depth-scale = " + std::to_string(o.depth_scale) +
                                    " must be > 0");
    if (!(o.min_z_m < o.max_z_m)) throw std::invalid_argument("--min must be < --max");
    if (o.runs < 1)
        throw std::invalid_argument("--runs = " + std::to_string(o.runs) + " must be >= 1");
    return o;
}

/// The 16-bit single-channel image at `path`, as stored (IMREAD_UNCHANGED).
cv::Mat read_depth(const std::string& path) {
    cv::Mat depth = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (depth.empty()) throw std::runtime_error(path + ": cannot read the image");
    if (depth.type() != CV_16UC1)
        throw std::runtime_error(path + ": a 16-bit single-channel image is expected");
    return depth;
}

/// Pinhole back-projection of the valid (non-zero) pixels into camera coordinates (m).
Cloud::Ptr back_project(const cv::Mat& depth, const Options& o) {
    auto cloud = std::make_shared<Cloud>();
    cloud->reserve(depth.total());
    for (int v = 0; v < depth.rows; ++v) {
        const std::uint16_t* row = depth.ptr<std::uint16_t>(v);
        for (int u = 0; u < depth.cols; ++u) {
            if (row[u] == 0) continue;
            const float z = static_cast<float>(row[u] * o.depth_scale);
            cloud->push_back(pcl::PointXYZ(static_cast<float>((u - o.cx) * z / o.fx),
                                           static_cast<float>((v - o.cy) * z / o.fy), z));
        }
    }
    return cloud;
}

std::vector<Step> run_once(const Options& o) {
    std::vector<Step> steps;
    auto t = Clock::now();
    const cv::Mat depth = read_depth(o.depth_path);
    steps.push_back({"read", seconds_since(t), depth.total()});

    t = Clock::now();
    Cloud::Ptr cloud = back_project(depth, o);
    steps.push_back({"back_project", seconds_since(t), cloud->size()});

    t = Clock::now();
    auto in_range = std::make_shared<Cloud>();
    pcl::PassThrough<pcl::PointXYZ> pass;
    pass.setInputCloud(cloud);
    pass.setFilterFieldName("z");
    pass.setFilterLimits(static_cast<float>(o.min_z_m), static_cast<float>(o.max_z_m));
    pass.filter(*in_range);
    steps.push_back({"passthrough", seconds_since(t), in_range->size()});

    t = Clock::now();
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(o.plane_distance_m);
    seg.setMaxIterations(o.plane_iterations);
    seg.setInputCloud(in_range);
    auto inliers = std::make_shared<pcl::PointIndices>();
    pcl::ModelCoefficients coefficients;
    seg.segment(*inliers, coefficients);
    auto off_plane = std::make_shared<Cloud>();
    pcl::ExtractIndices<pcl::PointXYZ> extract;
    extract.setInputCloud(in_range);
    extract.setIndices(inliers);
    extract.setNegative(true);
    extract.filter(*off_plane);
    steps.push_back({"plane", seconds_since(t), off_plane->size()});

    t = Clock::now();
    auto voxels = std::make_shared<Cloud>();
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    const float leaf = static_cast<float>(o.leaf_size_m);
    grid.setInputCloud(off_plane);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*voxels);
    steps.push_back({"voxel", seconds_since(t), voxels->size()});

    t = Clock::now();
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    tree->setInputCloud(voxels);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(o.cluster_tolerance_m);
    ec.setMinClusterSize(1);
    ec.setMaxClusterSize(std::numeric_limits<int>::max());
    ec.setSearchMethod(tree);
    ec.setInputCloud(voxels);
    ec.extract(clusters);
    auto object = std::make_shared<Cloud>();
    if (!clusters.empty()) {
        const auto largest = std::max_element(
            clusters.begin(), clusters.end(),
            [](const auto& a, const auto& b) { return a.indices.size() < b.indices.size(); });
        pcl::copyPointCloud(*voxels, largest->indices, *object);
    }
    steps.push_back({"cluster", seconds_since(t), object->size()});

    t = Clock::now();
    pcl::PointCloud<pcl::Normal> normals;
    if (!object->empty()) {
        pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne;
        ne.setInputCloud(object);
        ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
        ne.setKSearch(o.normal_k);
        // Normals are flipped towards this point (the camera origin) as they are computed.
        ne.setViewPoint(0.0f, 0.0f, 0.0f);
        ne.compute(normals);
    }
    steps.push_back({"normals", seconds_since(t), normals.size()});
    return steps;
}

long peak_rss_kb() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss;
}

std::string json_line(int run, const std::vector<Step>& steps) {
    std::ostringstream s;
    s << std::setprecision(6) << "{\"peer\": \"pcl\", \"run\": " << run << ", \"seconds\": {";
    double total = 0.0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
        s << (i ? ", " : "") << '"' << steps[i].name << "\": " << steps[i].seconds;
        total += steps[i].seconds;
    }
    s << "}, \"total_seconds\": " << total << ", \"points\": {";
    for (std::size_t i = 0; i < steps.size(); ++i)
        s << (i ? ", " : "") << '"' << steps[i].name << "\": " << steps[i].points;
    s << "}, \"peak_rss_kb\": " << peak_rss_kb() << "}";
    return s.str();
}

}  // namespace

int main(int argc, char** argv) {
    try {
        const Options o = parse_options(argc, argv);
        if (!o.write_png.empty()) {
            if (!cv::imwrite(o.write_png, read_depth(o.depth_path)))
                throw std::runtime_error(o.write_png + ": cannot write the PNG");
            return 0;
        }
        for (int run = 1; run <= o.runs; ++run)
            std::cout << json_line(run, run_once(o)) << std::endl;
        return 0;
    } catch (const std::invalid_argument& e) {
        std::cerr << "peer_pcl_depth: error: " << e.what() << std::endl;
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "peer_pcl_depth: error: " << e.what() << std::endl;
        return 1;
    }
}
