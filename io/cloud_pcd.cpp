#include "io/cloud_pcd.hpp"

#include <sstream>
#include <vector>

#include "io/atomic_file.hpp"

namespace fcgrasp {

void write_cloud_pcd(const std::string& path, const Cloud& cloud, const std::string& comment) {
    std::ostringstream out(std::ios::binary);
    const bool normals = cloud.has_normals();
    const std::size_t n = cloud.size();
    std::string names = "x y z";
    std::size_t columns = 3;
    if (normals) {
        names += " normal_x normal_y normal_z";
        columns += 3;
    }
    for (const PointField& f : cloud.fields) {
        names += " " + f.name;
        ++columns;
    }
    std::string sizes, types, counts;
    for (std::size_t c = 0; c < columns; ++c) {
        sizes += c ? " 4" : "4";
        types += c ? " F" : "F";
        counts += c ? " 1" : "1";
    }
    out << "# .PCD v0.7 - Point Cloud Data file format\n";
    if (!comment.empty()) out << "# " << comment << "\n";
    out << "VERSION 0.7\nFIELDS " << names << "\nSIZE " << sizes << "\nTYPE " << types << "\nCOUNT "
        << counts << "\nWIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n
        << "\nDATA binary\n";
    std::vector<float> row(columns);
    for (std::size_t i = 0; i < n; ++i) {
        std::size_t c = 0;
        for (int a = 0; a < 3; ++a) row[c++] = cloud.positions[i][a];
        if (normals)
            for (int a = 0; a < 3; ++a) row[c++] = cloud.normals[i][a];
        for (const PointField& f : cloud.fields) row[c++] = f.values[i];
        out.write(reinterpret_cast<const char*>(row.data()),
                  static_cast<std::streamsize>(columns * sizeof(float)));
    }
    write_file_atomically(path, out.str());
}

}  // namespace fcgrasp
