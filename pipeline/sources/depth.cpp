#include "pipeline/sources/depth.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <system_error>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "io/image_check.hpp"
#include "io/text_lines.hpp"
#include "pipeline/sources/scan.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {

namespace {

constexpr double kMatrixTolerance = 1e-9;

void check_regular_file(const std::string& path, const char* what) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) {
        throw InputError(path, std::string("file not found; expected ") + what);
    }
    if (!std::filesystem::is_regular_file(status)) {
        throw InputError(path, std::string("is not a regular file; expected ") + what);
    }
}

const char* depth_name(int depth) {
    switch (depth) {
        case CV_8U:
            return "8-bit";
        case CV_8S:
            return "8-bit signed";
        case CV_16U:
            return "16-bit";
        case CV_16S:
            return "16-bit signed";
        case CV_32S:
            return "32-bit integer";
        case CV_32F:
            return "32-bit float";
        case CV_64F:
            return "64-bit float";
        default:
            return "16-bit float";
    }
}

std::string describe_type(int type) {
    return std::string(depth_name(CV_MAT_DEPTH(type))) + " " + std::to_string(CV_MAT_CN(type)) +
           "-channel";
}

cv::Mat read_image(const std::string& path, const char* what) {
    check_regular_file(path, what);
    std::error_code ec;
    if (std::filesystem::file_size(path, ec) > (std::uintmax_t{1} << 30)) {
        throw InputError(path, std::string("is larger than 1 GiB; expected ") + what);
    }
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw InputError(path, "cannot be read");
    // OpenCV allocates by the header's size; ours is checked first.
    check_encoded_image(path, bytes, what);
    cv::Mat image;
    try {
        const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                             const_cast<char*>(bytes.data()));
        image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        throw InputError(path, std::string("OpenCV could not read the image: ") + e.what());
    }
    if (image.empty()) {
        throw InputError(path, std::string("cannot be decoded as an image; expected ") + what);
    }
    return image;
}

}  // namespace

LabelImage read_label_image(const std::string& path) {
    const char* what = "an 8- or 16-bit one-channel label image (PNG or TIFF)";
    const cv::Mat image = read_image(path, what);
    if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
        throw InputError(path, "is " + describe_type(image.type()) + "; expected " + what);
    LabelImage out;
    out.width = static_cast<std::uint32_t>(image.cols);
    out.height = static_cast<std::uint32_t>(image.rows);
    out.labels.resize(static_cast<std::size_t>(image.cols) * image.rows);
    for (int v = 0; v < image.rows; ++v)
        for (int u = 0; u < image.cols; ++u)
            out.labels[static_cast<std::size_t>(v) * image.cols + u] =
                image.depth() == CV_8U ? image.at<std::uint8_t>(v, u)
                                       : image.at<std::uint16_t>(v, u);
    return out;
}

void write_label_png(const std::string& path, const LabelImage& labels) {
    cv::Mat image(static_cast<int>(labels.height), static_cast<int>(labels.width), CV_16UC1);
    for (std::uint32_t v = 0; v < labels.height; ++v)
        for (std::uint32_t u = 0; u < labels.width; ++u)
            image.at<std::uint16_t>(static_cast<int>(v), static_cast<int>(u)) =
                labels.labels[static_cast<std::size_t>(v) * labels.width + u];
    bool ok = false;
    try {
        ok = cv::imwrite(path, image);
    } catch (const cv::Exception& e) {
        throw InputError(path, std::string("OpenCV could not write the label image: ") + e.what());
    }
    if (!ok) throw InputError(path, "could not write the label image");
}

namespace {

// A value for a message; YAML text may hold invalid UTF-8, on which plain dump() throws.
std::string dumped(const nlohmann::json& value) {
    return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

double number_at(const std::string& path, const nlohmann::json& value, const std::string& key) {
    if (!value.is_number()) {
        throw InputError(path, key + " = " + dumped(value) + " must be a number");
    }
    return value.get<double>();
}

std::array<double, 9> matrix_at(const std::string& path, const nlohmann::json& value,
                                const std::string& key) {
    if (!value.is_array() || value.size() != 9) {
        throw InputError(path, key + " must be a list of 9 numbers (3x3 camera matrix), got " +
                                   dumped(value).substr(0, 80));
    }
    std::array<double, 9> out{};
    for (std::size_t i = 0; i < 9; ++i) {
        out[i] = number_at(path, value[i], key + "[" + std::to_string(i) + "]");
    }
    return out;
}

Intrinsics from_row_major(const std::string& path, const std::array<double, 9>& K,
                          const std::string& key) {
    const bool zeros = std::abs(K[1]) <= kMatrixTolerance && std::abs(K[3]) <= kMatrixTolerance &&
                       std::abs(K[6]) <= kMatrixTolerance && std::abs(K[7]) <= kMatrixTolerance;
    if (!zeros || std::abs(K[8] - 1.0) > kMatrixTolerance) {
        std::string shown;
        for (const double k : K) shown += (shown.empty() ? "" : " ") + number_text(k);
        throw InputError(path, key + " = [" + shown +
                                   "] is not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1] "
                                   "(skew and the last row must be exact)");
    }
    return Intrinsics{K[0], K[4], K[2], K[5]};
}

Intrinsics intrinsics_from(const std::string& path, const nlohmann::json& root) {
    if (!root.is_object()) {
        throw InputError(path, "must hold a mapping of keys; found " + dumped(root).substr(0, 80));
    }
    if (root.contains("fx")) {
        Intrinsics out;
        double* fields[] = {&out.fx, &out.fy, &out.cx, &out.cy};
        const char* names[] = {"fx", "fy", "cx", "cy"};
        for (int i = 0; i < 4; ++i) {
            if (!root.contains(names[i])) {
                throw InputError(path, std::string("has fx but no ") + names[i] +
                                           "; fx fy cx cy are needed together");
            }
            *fields[i] = number_at(path, root[names[i]], names[i]);
        }
        return out;
    }
    for (const char* key : {"K", "k", "cam_K"}) {
        if (root.contains(key)) return from_row_major(path, matrix_at(path, root[key], key), key);
    }
    if (root.contains("camera_matrix")) {
        const nlohmann::json& matrix = root["camera_matrix"];
        if (!matrix.is_object() || !matrix.contains("data")) {
            throw InputError(path, "camera_matrix must be a mapping with 'data' (9 numbers)");
        }
        return from_row_major(path, matrix_at(path, matrix["data"], "camera_matrix.data"),
                              "camera_matrix.data");
    }
    if (root.contains("intrinsic_matrix")) {
        const std::array<double, 9> M =
            matrix_at(path, root["intrinsic_matrix"], "intrinsic_matrix");
        const std::array<double, 9> K = {M[0], M[3], M[6], M[1], M[4], M[7], M[2], M[5], M[8]};
        return from_row_major(path, K, "intrinsic_matrix (column-major)");
    }
    throw InputError(path,
                     "no intrinsics found; expected fx fy cx cy, K, k, cam_K, "
                     "camera_matrix.data or intrinsic_matrix");
}

}  // namespace

namespace {

/// The number between <tag> and </tag> inside `section` of a PCL grabber XML file, or NaN.
double xml_number(const std::string& text, const std::string& section, const std::string& tag) {
    const std::size_t start = text.find("<" + section + ">");
    const std::size_t end = text.find("</" + section + ">", start);
    if (start == std::string::npos || end == std::string::npos) return std::nan("");
    const std::string body = text.substr(start, end - start);
    const std::size_t open = body.find("<" + tag + ">");
    if (open == std::string::npos) return std::nan("");
    const std::size_t from = open + tag.size() + 2;
    const std::size_t close = body.find("</" + tag + ">", from);
    if (close == std::string::npos) return std::nan("");
    double value = std::nan("");
    const std::string number = body.substr(from, close - from);
    const char* first = number.data();
    while (first < number.data() + number.size() &&
           std::isspace(static_cast<unsigned char>(*first)))
        ++first;
    std::from_chars(first, number.data() + number.size(), value);
    return value;
}

/// PCL's OpenNI grabber intrinsics (<depth><focal_length_x>...</depth>, with
/// z_multiplication_factor in metres per unit).
IntrinsicsFile read_pcl_xml(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot be opened for reading");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    IntrinsicsFile out;
    const char* tags[] = {"focal_length_x", "focal_length_y", "principal_point_x",
                          "principal_point_y"};
    double* values[] = {&out.intrinsics.fx, &out.intrinsics.fy, &out.intrinsics.cx,
                        &out.intrinsics.cy};
    for (int i = 0; i < 4; ++i) {
        *values[i] = xml_number(text, "depth", tags[i]);
        if (std::isnan(*values[i]))
            throw InputError(path, std::string("has no <depth><") + tags[i] +
                                       "> (expected PCL's grabber XML: <depth> with "
                                       "focal_length_x/y, principal_point_x/y)");
    }
    const double z = xml_number(text, "depth", "z_multiplication_factor");
    if (!std::isnan(z)) out.depth_scale_m = z;
    return out;
}

}  // namespace

IntrinsicsFile read_intrinsics_file(const std::string& path) {
    check_regular_file(path, "camera intrinsics (ROS CameraInfo YAML, JSON or PCL grabber XML)");
    const std::string ext = text::lower_extension(path);
    IntrinsicsFile out;
    if (ext == ".xml") {
        out = read_pcl_xml(path);
    } else {
        nlohmann::json root;
        if (ext == ".json") {
            std::ifstream in(path);
            if (!in) throw InputError(path, "cannot be opened for reading");
            try {
                root = nlohmann::json::parse(in);
            } catch (const nlohmann::json::exception& e) {
                throw InputError(path, std::string("is not valid JSON: ") + e.what());
            }
        } else {
            try {
                root = yaml_to_json(YAML::LoadFile(path), YamlScalars::kNumbers);
            } catch (const YAML::Exception& e) {
                throw InputError(path, std::string("is not valid YAML: ") + e.what());
            }
        }
        out.intrinsics = intrinsics_from(path, root);
        // BOP / LineMOD camera.json: depth_scale multiplies the image to millimetres.
        if (root.is_object() && root.contains("depth_scale")) {
            const double mm = number_at(path, root["depth_scale"], "depth_scale");
            if (!std::isfinite(mm) || !(mm > 0.0))
                throw InputError(path, "depth_scale = " + dumped(root["depth_scale"]) +
                                           " must be > 0 (millimetres per depth unit)");
            out.depth_scale_m = 0.001 * mm;
        }
    }
    try {
        out.intrinsics.validate();
    } catch (const InputError& e) {
        throw InputError(path, e.subject() + " " + e.message());
    }
    if (out.depth_scale_m && !(*out.depth_scale_m > 0.0 && std::isfinite(*out.depth_scale_m)))
        throw InputError(path, "the depth scale must be > 0");
    return out;
}

Intrinsics read_intrinsics(const std::string& path) {
    return read_intrinsics_file(path).intrinsics;
}

Cloud depth_to_cloud(const std::string& path, const Intrinsics& intrinsics, double depth_scale,
                     const std::optional<std::string>& mask_path,
                     const std::optional<Eigen::Isometry3d>& T_world_camera, DepthCut* cut,
                     DepthImage* image, std::size_t* holes) {
    intrinsics.validate();
    if (!std::isfinite(depth_scale) || depth_scale <= 0.0) {
        throw InputError("depth_scale", "= " + number_text(depth_scale) +
                                            " must be finite and > 0 (metres per depth unit, "
                                            "e.g. 0.001 for millimetres)");
    }
    if (T_world_camera && !T_world_camera->matrix().allFinite()) {
        throw InputError("T_world_camera", "has non-finite entries; a pose must be finite");
    }
    const char* depth_what = "a depth image (16-bit or 32-bit float single-channel PNG/TIFF)";
    const cv::Mat depth = read_image(path, depth_what);
    if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1) {
        throw InputError(path, "16-bit or 32-bit float single-channel image expected, got " +
                                   describe_type(depth.type()));
    }
    cv::Mat mask;
    if (mask_path) {
        mask = read_image(*mask_path, "a mask (8-bit single-channel image, nonzero = keep)");
        if (mask.type() != CV_8UC1) {
            throw InputError(*mask_path, "8-bit single-channel mask expected, got " +
                                             describe_type(mask.type()));
        }
        if (mask.size() != depth.size()) {
            throw InputError(*mask_path, "the mask is " + std::to_string(mask.cols) + "x" +
                                             std::to_string(mask.rows) + " but the depth image " +
                                             path + " is " + std::to_string(depth.cols) + "x" +
                                             std::to_string(depth.rows) +
                                             "; they must be the same size");
        }
    }

    const Eigen::Isometry3d T = T_world_camera.value_or(Eigen::Isometry3d::Identity());
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    const bool metric = depth.type() == CV_32FC1;
    const int width = depth.cols, height = depth.rows;
    const float z_min = cut ? static_cast<float>(cut->min_m) : 0.0f;
    const float z_max = cut ? static_cast<float>(cut->max_m) : std::numeric_limits<float>::max();
    const float scale = static_cast<float>(depth_scale);
    const float fx = static_cast<float>(intrinsics.fx), fy = static_cast<float>(intrinsics.fy);
    const float cx = static_cast<float>(intrinsics.cx), cy = static_cast<float>(intrinsics.cy);
    if (image) {
        image->width = static_cast<std::uint32_t>(width);
        image->height = static_cast<std::uint32_t>(height);
        image->z_m.assign(static_cast<std::size_t>(width) * height, 0.0f);
    }

    // Each row writes its valid points at the start of its own slice of the output; the slices
    // are then closed up in order, so the cloud is row-major whatever the thread count.
    Cloud cloud;
    cloud.positions.resize(static_cast<std::size_t>(width) * height);
    std::vector<std::uint32_t> row_count(height, 0), row_near(height, 0), row_far(height, 0),
        row_holes(height, 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const auto& rows) {
        for (int v = rows.begin(); v != rows.end(); ++v) {
            const std::uint8_t* keep = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(v);
            const std::uint16_t* d16 = metric ? nullptr : depth.ptr<std::uint16_t>(v);
            const float* d32 = metric ? depth.ptr<float>(v) : nullptr;
            float* z_row =
                image ? image->z_m.data() + static_cast<std::size_t>(v) * width : nullptr;
            Eigen::Vector3f* out = cloud.positions.data() + static_cast<std::size_t>(v) * width;
            const float y_over_z = (static_cast<float>(v) - cy) / fy;
            std::uint32_t count = 0, near = 0, far = 0, holes_here = 0;
            for (int u = 0; u < width; ++u) {
                const float z = metric ? d32[u] : static_cast<float>(d16[u]) * scale;
                if (!(std::isfinite(z) && z > 0.0f) || (keep != nullptr && keep[u] == 0)) {
                    ++holes_here;
                    continue;
                }
                if (z_row) z_row[u] = z;
                if (z < z_min) {
                    ++near;
                    continue;
                }
                if (z > z_max) {
                    ++far;
                    continue;
                }
                const Eigen::Vector3f p((static_cast<float>(u) - cx) / fx * z, y_over_z * z, z);
                out[count++] = R * p + t;
            }
            row_count[v] = count;
            row_near[v] = near;
            row_far[v] = far;
            row_holes[v] = holes_here;
        }
    });
    std::size_t filled = 0, near = 0, far = 0, holes_total = 0;
    for (int v = 0; v < height; ++v) {
        const Eigen::Vector3f* row = cloud.positions.data() + static_cast<std::size_t>(v) * width;
        if (filled != static_cast<std::size_t>(v) * width)
            std::copy(row, row + row_count[v], cloud.positions.data() + filled);
        filled += row_count[v];
        near += row_near[v];
        far += row_far[v];
        holes_total += row_holes[v];
    }
    cloud.positions.resize(filled);
    if (cut) {
        cut->near += near;
        cut->far += far;
    }
    if (holes) *holes += holes_total;
    Sensor camera;
    camera.T_world_sensor = T;
    camera.has_axis = true;
    camera.intrinsics = intrinsics;
    camera.image_width = static_cast<std::uint32_t>(width);
    camera.image_height = static_cast<std::uint32_t>(height);
    cloud.sensors.push_back(camera);
    return cloud;
}

Cloud fuse_depth_frames(const std::vector<DepthFrame>& frames, const Intrinsics& intrinsics,
                        double depth_scale, DepthCut* cut, std::vector<DepthImage>* images,
                        std::size_t* holes) {
    if (frames.size() > 65535)
        throw InputError("source.frames",
                         std::to_string(frames.size()) + " frames; at most 65535 are supported");
    Cloud out;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const DepthFrame& frame = frames[i];
        DepthImage image;
        const Cloud frame_cloud =
            depth_to_cloud(frame.depth_path, intrinsics, depth_scale, frame.mask_path,
                           frame.T_world_camera, cut, images ? &image : nullptr, holes);
        // Sensor i is frame i, also for a frame without a valid pixel.
        out.sensors.push_back(frame_cloud.sensors.front());
        out.positions.insert(out.positions.end(), frame_cloud.positions.begin(),
                             frame_cloud.positions.end());
        out.sensor_ids.insert(out.sensor_ids.end(), frame_cloud.size(),
                              static_cast<std::uint16_t>(i));
        if (images) {
            image.sensor = static_cast<std::uint32_t>(i);
            images->push_back(std::move(image));
        }
    }
    if (out.sensors.size() < 2) out.sensor_ids.clear();
    return out;
}

}  // namespace fcgrasp
