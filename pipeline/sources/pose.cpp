#include "pipeline/sources/pose.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

constexpr double kMinQuaternionNorm = 1e-6;
constexpr double kMatrixTolerance = 1e-6;

std::string format_list(const double* values, std::size_t count) {
    std::string out = "(";
    for (std::size_t i = 0; i < count; ++i) out += (i ? " " : "") + number_text(values[i]);
    return out + ")";
}

std::vector<std::string> split(const std::string& line) {
    std::istringstream in(line);
    std::vector<std::string> tokens;
    for (std::string token; in >> token;) tokens.push_back(token);
    return tokens;
}

std::ifstream open_text(const std::string& path, const char* what) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) {
        throw InputError(path, std::string("file not found; expected ") + what);
    }
    if (!std::filesystem::is_regular_file(status)) {
        throw InputError(path, std::string("is not a regular file; expected ") + what);
    }
    std::ifstream in(path);
    if (!in) throw InputError(path, "cannot be opened for reading");
    return in;
}

// Numbers tokens[first, first + count) of a line, or an error naming the offending token.
std::vector<double> parse_numbers(const std::vector<std::string>& tokens, std::size_t first,
                                  const std::string& path, const std::string& where) {
    std::vector<double> values;
    for (std::size_t i = first; i < tokens.size(); ++i) {
        double value = 0.0;
        if (!text::parse_double(tokens[i], value)) {
            throw InputError(path, where + "'" + tokens[i] + "' is not a number");
        }
        values.push_back(value);
    }
    return values;
}

Eigen::Isometry3d parse_pose_at(const std::vector<double>& values, const std::string& path,
                                const std::string& where) {
    try {
        return parse_pose(values, path);
    } catch (const InputError& e) {
        throw InputError(path, where + e.message());
    }
}

}  // namespace

Eigen::Isometry3d parse_pose(const std::vector<double>& values, const std::string& subject) {
    if (values.size() != 7 && values.size() != 16) {
        throw InputError(subject,
                         "a pose needs 7 values [tx, ty, tz, qx, qy, qz, qw] or 16 "
                         "values (row-major 4x4 matrix), got " +
                             std::to_string(values.size()));
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) {
            throw InputError(subject, "pose value " + std::to_string(i) + " = " +
                                          number_text(values[i]) + " must be finite");
        }
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (values.size() == 7) {
        Eigen::Quaterniond q(values[6], values[3], values[4], values[5]);
        const double norm = q.norm();
        if (norm < kMinQuaternionNorm) {
            throw InputError(subject, "quaternion (qx qy qz qw) = " + format_list(&values[3], 4) +
                                          " has norm " + number_text(norm) +
                                          "; it must be >= 1e-6 (it is normalised)");
        }
        q.coeffs() /= norm;
        T.linear() = q.toRotationMatrix();
        T.translation() = Eigen::Vector3d(values[0], values[1], values[2]);
        return T;
    }
    const Eigen::Matrix4d M =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(values.data());
    const Eigen::RowVector4d last_row = M.row(3);
    if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > kMatrixTolerance) {
        throw InputError(subject, "the last row of the 4x4 pose is " + format_list(&values[12], 4) +
                                      "; it must be (0 0 0 1)");
    }
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > kMatrixTolerance) {
        throw InputError(subject,
                         "the rotation block of the 4x4 pose is not orthonormal (max "
                         "|RᵀR − I| = " +
                             number_text(error) + "); it must be within 1e-6");
    }
    if (R.determinant() < 0.0) {
        throw InputError(subject,
                         "the rotation block of the 4x4 pose is a reflection "
                         "(determinant −1); it must be a rotation (determinant +1)");
    }
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
}

std::vector<TimedPose> read_tum_trajectory(const std::string& path) {
    std::ifstream in = open_text(path, "a TUM trajectory (timestamp tx ty tz qx qy qz qw)");
    std::vector<TimedPose> poses;
    std::size_t line_number = 0;
    for (std::string line; std::getline(in, line);) {
        ++line_number;
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty() || tokens[0][0] == '#') continue;
        const std::string where = "line " + std::to_string(line_number) + ": ";
        if (tokens.size() != 8) {
            throw InputError(path, where + "has " + std::to_string(tokens.size()) +
                                       " values; expected 8 (timestamp tx ty tz qx qy qz qw)");
        }
        const std::vector<double> numbers = parse_numbers(tokens, 0, path, where);
        if (!std::isfinite(numbers[0])) {
            throw InputError(path, where + "timestamp " + tokens[0] + " must be finite");
        }
        TimedPose pose;
        pose.timestamp = numbers[0];
        pose.T_world_sensor =
            parse_pose_at(std::vector<double>(numbers.begin() + 1, numbers.end()), path, where);
        poses.push_back(pose);
    }
    return poses;
}

std::vector<NamedPose> read_bunny_conf(const std::string& path) {
    std::ifstream in = open_text(path,
                                 "a bun.conf registration file (bmesh file tx ty tz qx "
                                 "qy qz qw)");
    const std::filesystem::path directory = std::filesystem::path(path).parent_path();
    std::vector<NamedPose> poses;
    std::size_t line_number = 0;
    for (std::string line; std::getline(in, line);) {
        ++line_number;
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty() || tokens[0][0] == '#' || tokens[0] == "camera") continue;
        const std::string where = "line " + std::to_string(line_number) + ": ";
        if (tokens[0] != "bmesh") {
            throw InputError(
                path, where + "unknown keyword '" + tokens[0] + "'; expected 'camera' or 'bmesh'");
        }
        if (tokens.size() != 9) {
            throw InputError(path, where + "a bmesh line has " + std::to_string(tokens.size()) +
                                       " entries; expected 9 (bmesh file tx ty tz qx qy qz qw)");
        }
        std::vector<double> numbers = parse_numbers(tokens, 2, path, where);
        // bun.conf stores the inverse rotation (world = Rᵀ·p + t): conjugate the quaternion.
        for (std::size_t i = 3; i < 6; ++i) numbers[i] = -numbers[i];
        NamedPose pose;
        pose.file = tokens[1];
        const std::filesystem::path file(pose.file);
        pose.path = file.is_absolute() ? file.string() : (directory / file).string();
        pose.T_world_scan = parse_pose_at(numbers, path, where);
        poses.push_back(pose);
    }
    return poses;
}

}  // namespace fcgrasp
