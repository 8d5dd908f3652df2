#include "pipeline/io/cloud_pcd.hpp"

#include <sstream>

#include "pipeline/io/atomic_file.hpp"

namespace fcgrasp {

void write_cloud_pcd(const std::string& path, const Cloud& cloud, const std::string& comment) {
    std::ostringstream out(std::ios::binary);
    const bool normals = cloud.has_normals();
    const std::size_t n = cloud.size();
    const std::size_t width = cloud.organised() ? cloud.width : n;
    const std::size_t height = cloud.organised() ? cloud.height : 1;
    out << "# .PCD v0.7 - Point Cloud Data file format\n";
    if (!comment.empty()) out << "# " << comment << "\n";
    out << "VERSION 0.7\n"
        << (normals ? "FIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\nTYPE F F F F F "
                      "F\nCOUNT 1 1 1 1 1 1\n"
                    : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
        << "WIDTH " << width << "\nHEIGHT " << height << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n
        << "\nDATA binary\n";
    for (std::size_t i = 0; i < n; ++i) {
        float v[6];
        for (int a = 0; a < 3; ++a) v[a] = static_cast<float>(cloud.positions[i][a]);
        if (normals)
            for (int a = 0; a < 3; ++a) v[3 + a] = static_cast<float>(cloud.normals[i][a]);
        out.write(reinterpret_cast<const char*>(v), (normals ? 6 : 3) * sizeof(float));
    }
    write_file_atomically(path, out.str());
}

}  // namespace fcgrasp
