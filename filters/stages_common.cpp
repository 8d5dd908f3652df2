#include "filters/stages_common.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "grasp/error.hpp"

namespace fcgrasp {

void check_stage_input(const char* stage, const Cloud& in) {
    const std::size_t n = in.size();
    if (n == 0) throw InputError(stage, "input cloud has no points; expected at least one");
    const auto check_field = [&](std::size_t size, const std::string& name) {
        if (size != 0 && size != n) {
            throw InputError(stage, "input has " + std::to_string(size) + " " + name + " for " +
                                        std::to_string(n) +
                                        " points; expected none or one per point");
        }
    };
    check_field(in.normals.size(), "normals");
    check_field(in.sensor_ids.size(), "sensor ids");
    for (const PointField& f : in.fields) check_field(f.values.size(), "values of " + f.name);
}

void require_points_left(const char* stage, std::size_t kept, std::size_t in,
                         const std::string& hint) {
    if (kept == 0) {
        throw EmptyResultError(stage,
                               "removed every point (" + std::to_string(in) + " in): " + hint);
    }
}

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl_xyz(const std::vector<Eigen::Vector3f>& positions) {
    auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    out->resize(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
        const Eigen::Vector3f& p = positions[i];
        (*out)[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
    }
    out->width = static_cast<std::uint32_t>(positions.size());
    out->height = 1;
    out->is_dense = true;
    return out;
}

bool cell_of(const Eigen::Vector3f& p, double cell_size, CellKey& key) {
    constexpr double kMaxKey = 4.611686018427387904e18;  // 2^62
    for (int a = 0; a < 3; ++a) {
        const double cell = std::floor(static_cast<double>(p[a]) / cell_size);
        if (!(std::abs(cell) < kMaxKey)) return false;
        key[a] = static_cast<std::int64_t>(cell);
    }
    return true;
}

CellIndex::CellIndex(std::size_t expected) {
    std::size_t size = 16;
    while (size < 2 * expected) size *= 2;
    slots_.assign(size, kNone);
    mask_ = size - 1;
    keys_.reserve(expected);
}

std::size_t CellIndex::slot_of(const CellKey& key) const {
    // Multiply-xorshift mixing (as in splitmix64) of the three coordinates.
    std::uint64_t h = static_cast<std::uint64_t>(key[0]) * 0x9e3779b97f4a7c15ull;
    h ^= static_cast<std::uint64_t>(key[1]) + 0x632be59bd9b4e019ull + (h << 6) + (h >> 2);
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= static_cast<std::uint64_t>(key[2]) + 0x94d049bb133111ebull + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0x94d049bb133111ebull;
    h ^= h >> 29;
    std::size_t slot = static_cast<std::size_t>(h) & mask_;
    const auto differs = [&](const CellKey& k) {
        return k[0] != key[0] || k[1] != key[1] || k[2] != key[2];
    };
    while (slots_[slot] != kNone && differs(keys_[slots_[slot]])) slot = (slot + 1) & mask_;
    return slot;
}

void CellIndex::grow() {
    slots_.assign(2 * slots_.size(), kNone);
    mask_ = slots_.size() - 1;
    for (std::uint32_t id = 0; id < keys_.size(); ++id) slots_[slot_of(keys_[id])] = id;
}

std::uint32_t CellIndex::insert(const CellKey& key) {
    std::size_t slot = slot_of(key);
    if (slots_[slot] != kNone) return slots_[slot];
    if (2 * (keys_.size() + 1) > slots_.size()) {
        keys_.push_back(key);
        grow();
        return static_cast<std::uint32_t>(keys_.size() - 1);
    }
    const auto id = static_cast<std::uint32_t>(keys_.size());
    keys_.push_back(key);
    slots_[slot] = id;
    return id;
}

std::uint32_t CellIndex::find(const CellKey& key) const { return slots_[slot_of(key)]; }

std::optional<PackedGrid> PackedGrid::make(const std::vector<Eigen::Vector3f>& points,
                                           double cell_size) {
    if (points.empty()) return std::nullopt;
    Eigen::Vector3f lo = points[0], hi = lo;
    for (const Eigen::Vector3f& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    CellKey a, b;
    if (!cell_of(lo, cell_size, a) || !cell_of(hi, cell_size, b)) return std::nullopt;
    for (int i = 0; i < 3; ++i)
        if (b[i] - a[i] >= (std::int64_t{1} << 21)) return std::nullopt;
    PackedGrid g;
    g.cell_size_ = cell_size;
    g.corner_ = a;
    return g;
}

namespace {
std::size_t packed_slot(std::uint64_t key, std::size_t mask) {
    std::uint64_t h = key * 0x9e3779b97f4a7c15ull;
    h ^= h >> 32;
    return static_cast<std::size_t>(h) & mask;
}
}  // namespace

PackedIndex::PackedIndex(std::size_t expected) {
    std::size_t size = 16;
    while (size < 2 * expected) size *= 2;
    slots_.assign(size, CellIndex::kNone);
    mask_ = size - 1;
    keys_.reserve(expected);
}

void PackedIndex::grow() {
    slots_.assign(2 * slots_.size(), CellIndex::kNone);
    mask_ = slots_.size() - 1;
    for (std::uint32_t id = 0; id < keys_.size(); ++id) {
        std::size_t slot = packed_slot(keys_[id], mask_);
        while (slots_[slot] != CellIndex::kNone) slot = (slot + 1) & mask_;
        slots_[slot] = id;
    }
}

std::uint32_t PackedIndex::insert(std::uint64_t key) {
    std::size_t slot = packed_slot(key, mask_);
    while (slots_[slot] != CellIndex::kNone) {
        if (keys_[slots_[slot]] == key) return slots_[slot];
        slot = (slot + 1) & mask_;
    }
    const auto id = static_cast<std::uint32_t>(keys_.size());
    keys_.push_back(key);
    if (2 * keys_.size() > slots_.size()) {
        grow();
    } else {
        slots_[slot] = id;
    }
    return id;
}

std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound) {
    // Reject the lowest 2^64 mod bound values so every residue is equally likely.
    const std::uint64_t threshold = (0 - bound) % bound;
    for (;;) {
        const std::uint64_t r = rng();
        if (r >= threshold) return r % bound;
    }
}

std::string vector_text(const Eigen::Vector3f& v) { return vector_text(v.cast<double>().eval()); }

std::string vector_text(const Eigen::Vector3d& v) {
    return "[" + number_text(v.x()) + ", " + number_text(v.y()) + ", " + number_text(v.z()) + "]";
}

}  // namespace fcgrasp
