#include "geometry/triangle_mesh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <unordered_map>
#include <utility>

#include "geometry/raycast_scene.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

// Same construction as in torus.cpp: independent of the standard library's distributions.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// ---------------------------------------------------------------------------------------------
// Orientation

// Face areas; throws for indices past the vertex list and non-finite areas.
std::vector<double> face_areas(const TriangleMesh& mesh) {
    const std::size_t n_vertices = mesh.vertices.size();
    std::vector<double> area(mesh.faces.size());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        const auto& face = mesh.faces[f];
        for (std::uint32_t index : face) {
            if (index >= n_vertices) {
                throw InputError("mesh", "face " + std::to_string(f) + " indexes vertex " +
                                             std::to_string(index) + " but there are " +
                                             std::to_string(n_vertices) + " vertices");
            }
        }
        const Eigen::Vector3d& a = mesh.vertices[face[0]];
        area[f] = 0.5 * (mesh.vertices[face[1]] - a).cross(mesh.vertices[face[2]] - a).norm();
        if (!std::isfinite(area[f])) {
            throw InputError("mesh", "face " + std::to_string(f) +
                                         " has a non-finite area; vertices must be finite");
        }
    }
    return area;
}

// One id per distinct position (exact equality; -0 and +0 are the same), so that faces meeting
// at duplicated vertices (seams of UV maps, STL-like soups) are still neighbours.
std::vector<std::uint32_t> weld_vertices(const std::vector<Eigen::Vector3d>& vertices) {
    struct Key {
        double x, y, z;
        bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            const std::hash<double> h;
            std::size_t seed = h(k.x);
            seed ^= h(k.y) + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
            seed ^= h(k.z) + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
            return seed;
        }
    };
    const auto positive_zero = [](double v) { return v == 0.0 ? 0.0 : v; };
    std::unordered_map<Key, std::uint32_t, KeyHash> ids;
    ids.reserve(vertices.size());
    std::vector<std::uint32_t> welded(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
        const Key key{positive_zero(vertices[i].x()), positive_zero(vertices[i].y()),
                      positive_zero(vertices[i].z())};
        welded[i] = ids.emplace(key, static_cast<std::uint32_t>(ids.size())).first->second;
    }
    return welded;
}

// Edge adjacency of the faces with area: slot 3·f + k is face f's edge from corner k to k + 1.
struct FaceGraph {
    std::vector<std::int64_t> neighbour;  // the other face of a two-face edge, or -1
    std::vector<char> same_direction;     // both faces run along the edge the same way
    std::vector<char> touches_rim;        // face f has a boundary or non-manifold edge
    std::vector<char> active;             // has area and is not a duplicate: takes part
    std::vector<std::int64_t> twin;       // the first face on the same corners, or -1
    std::vector<char> twin_same;          // ... listed in the same cyclic order
};

FaceGraph build_face_graph(const TriangleMesh& mesh, const std::vector<double>& area,
                           MeshOrientStats& stats) {
    const std::size_t n_faces = mesh.faces.size();
    const std::vector<std::uint32_t> id = weld_vertices(mesh.vertices);
    struct EdgeUse {
        std::uint32_t count = 0;
        std::size_t slot[2] = {0, 0};
        bool forward[2] = {false, false};
    };
    std::unordered_map<std::uint64_t, EdgeUse> edges;
    edges.reserve(2 * n_faces);
    struct CornersHash {
        std::size_t operator()(const std::array<std::uint32_t, 3>& c) const {
            return std::hash<std::uint64_t>()((static_cast<std::uint64_t>(c[0]) << 42) ^
                                              (static_cast<std::uint64_t>(c[1]) << 21) ^ c[2]);
        }
    };
    std::unordered_map<std::array<std::uint32_t, 3>, std::size_t, CornersHash> first_on;
    first_on.reserve(n_faces);
    FaceGraph graph;
    graph.active.assign(n_faces, 0);
    graph.twin.assign(n_faces, -1);
    graph.twin_same.assign(n_faces, 0);
    const auto edge_key = [&](std::size_t f, int k, bool& forward) {
        const std::uint32_t u = id[mesh.faces[f][k]];
        const std::uint32_t v = id[mesh.faces[f][(k + 1) % 3]];
        forward = u < v;
        return (static_cast<std::uint64_t>(std::min(u, v)) << 32) | std::max(u, v);
    };
    for (std::size_t f = 0; f < n_faces; ++f) {
        if (!(area[f] > 0.0)) {
            ++stats.degenerate_faces;
            continue;
        }
        // A face repeated on the same corners (scanned meshes have them) would make its edges
        // look non-manifold; it follows its first copy instead.
        const std::array<std::uint32_t, 3> corners = {id[mesh.faces[f][0]], id[mesh.faces[f][1]],
                                                      id[mesh.faces[f][2]]};
        std::array<std::uint32_t, 3> sorted = corners;
        std::sort(sorted.begin(), sorted.end());
        const auto [first, inserted] = first_on.emplace(sorted, f);
        if (!inserted) {
            ++stats.duplicate_faces;
            const auto& other = mesh.faces[first->second];
            const std::array<std::uint32_t, 3> twin = {id[other[0]], id[other[1]], id[other[2]]};
            graph.twin[f] = static_cast<std::int64_t>(first->second);
            // Same cyclic order: corners[0] sits in twin at some k and the next ones follow.
            const int k = twin[0] == corners[0] ? 0 : twin[1] == corners[0] ? 1 : 2;
            graph.twin_same[f] = twin[(k + 1) % 3] == corners[1];
            continue;
        }
        graph.active[f] = 1;
        for (int k = 0; k < 3; ++k) {
            bool forward = false;
            EdgeUse& use = edges[edge_key(f, k, forward)];
            if (use.count < 2) {
                use.slot[use.count] = 3 * f + static_cast<std::size_t>(k);
                use.forward[use.count] = forward;
            }
            ++use.count;
        }
    }
    graph.neighbour.assign(3 * n_faces, -1);
    graph.same_direction.assign(3 * n_faces, 0);
    graph.touches_rim.assign(n_faces, 0);
    for (const auto& [key, use] : edges) {
        if (use.count == 2) {
            for (int i = 0; i < 2; ++i) {
                graph.neighbour[use.slot[i]] = static_cast<std::int64_t>(use.slot[1 - i] / 3);
                graph.same_direction[use.slot[i]] = use.forward[0] == use.forward[1];
            }
            continue;
        }
        ++(use.count == 1 ? stats.boundary_edges : stats.non_manifold_edges);
    }
    for (std::size_t f = 0; f < n_faces; ++f) {
        if (!graph.active[f]) continue;
        for (int k = 0; k < 3; ++k) {
            if (graph.neighbour[3 * f + static_cast<std::size_t>(k)] < 0) graph.touches_rim[f] = 1;
        }
    }
    return graph;
}

struct Component {
    std::vector<std::size_t> faces;  // breadth-first order
    bool open = false;               // has a boundary or non-manifold edge
    bool conflicted = false;         // two neighbours could not agree
};

// Breadth-first over two-face edges, choosing each face's winding (+1 stored, -1 reversed) to
// run against its neighbour's along the shared edge, as in a consistently oriented surface.
std::vector<Component> consistent_components(const FaceGraph& graph,
                                             std::vector<signed char>& winding,
                                             MeshOrientStats& stats) {
    std::vector<Component> components;
    for (std::size_t seed = 0; seed < graph.active.size(); ++seed) {
        if (!graph.active[seed] || winding[seed] != 0) continue;
        Component part;
        winding[seed] = 1;
        part.faces.push_back(seed);
        for (std::size_t head = 0; head < part.faces.size(); ++head) {
            const std::size_t f = part.faces[head];
            part.open = part.open || graph.touches_rim[f];
            for (std::size_t k = 3 * f; k < 3 * f + 3; ++k) {
                const std::int64_t g = graph.neighbour[k];
                if (g < 0) continue;
                const auto gi = static_cast<std::size_t>(g);
                const auto wanted =
                    static_cast<signed char>(graph.same_direction[k] ? -winding[f] : winding[f]);
                if (winding[gi] == 0) {
                    winding[gi] = wanted;
                    part.faces.push_back(gi);
                } else if (winding[gi] != wanted && f < gi) {
                    ++stats.winding_conflicts;
                    part.conflicted = true;
                }
            }
        }
        components.push_back(std::move(part));
    }
    return components;
}

// Signed volume of a closed component with the chosen windings, relative to one of its vertices
// (a closed surface's volume does not depend on the origin; a near one keeps the digits).
double component_volume(const TriangleMesh& mesh, const std::vector<std::size_t>& faces,
                        const std::vector<signed char>& winding) {
    const Eigen::Vector3d origin = mesh.vertices[mesh.faces[faces.front()][0]];
    double six_volume = 0.0;
    for (const std::size_t f : faces) {
        const Eigen::Vector3d a = mesh.vertices[mesh.faces[f][0]] - origin;
        const Eigen::Vector3d b = mesh.vertices[mesh.faces[f][1]] - origin;
        const Eigen::Vector3d c = mesh.vertices[mesh.faces[f][2]] - origin;
        six_volume += winding[f] * a.dot(b.cross(c));
    }
    return six_volume / 6.0;
}

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

// Ray votes on which side of a face is inside, against the whole mesh in one Embree scene.
class FaceVoter {
  public:
    FaceVoter(const TriangleMesh& mesh, const std::vector<double>& area,
              const MeshOrientParams& params)
        : mesh_(mesh), params_(params) {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        Eigen::Vector3d hi = -lo;
        for (const auto& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
        // Past Embree's single-precision rounding of the own face and past the overlapping,
        // nearly coincident patches of scanned meshes, yet far below any real wall thickness.
        const double extent =
            (hi - lo).norm() + std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
        epsilon_ = 1e-4 * extent;
        std::vector<std::array<std::uint32_t, 3>> faces;
        for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
            if (area[f] > 0.0) faces.push_back(mesh.faces[f]);
        }
        scene_.add_triangles(mesh.vertices, faces);
        scene_.commit();
    }

    // For each face: the rays' verdict that the side its normal (winding as chosen) points to is
    // inside (> 0), outside (< 0) or a tie (0).
    std::vector<int> vote(const std::vector<std::size_t>& faces,
                          const std::vector<signed char>& winding, int rays_per_side) const {
        std::vector<int> votes(faces.size(), 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, faces.size(), 16),
                          [&](const tbb::blocked_range<std::size_t>& range) {
                              for (std::size_t i = range.begin(); i != range.end(); ++i) {
                                  votes[i] = vote_one(faces[i], winding[faces[i]], rays_per_side);
                              }
                          });
        return votes;
    }

  private:
    int vote_one(std::size_t f, int winding, int rays_per_side) const {
        const auto& face = mesh_.faces[f];
        const Eigen::Vector3d& a = mesh_.vertices[face[0]];
        const Eigen::Vector3d& b = mesh_.vertices[face[1]];
        const Eigen::Vector3d& c = mesh_.vertices[face[2]];
        const Eigen::Vector3d centroid = (a + b + c) / 3.0;
        const Eigen::Vector3d n = winding * (b - a).cross(c - a).normalized();
        const Eigen::Vector3d u = n.unitOrthogonal();
        const Eigen::Vector3d v = n.cross(u);
        std::mt19937_64 rng(splitmix64(params_.seed ^ splitmix64(f)));
        int score = 0;
        for (const double side : {1.0, -1.0}) {
            for (int r = 0; r < rays_per_side; ++r) {
                // Cosine-distributed about side·n: few rays graze the face's own plane.
                const double radius = std::sqrt(uniform01(rng));
                const double phi = 2.0 * M_PI * uniform01(rng);
                const double height = std::sqrt(std::max(0.0, 1.0 - radius * radius));
                const Eigen::Vector3d direction =
                    radius * std::cos(phi) * u + radius * std::sin(phi) * v + side * height * n;
                const int crossings =
                    scene_.count_crossings(centroid, direction, epsilon_, epsilon_);
                // An odd count: this side is enclosed (inside); even (escaping too): outside.
                score += static_cast<int>(side) * (crossings % 2 == 1 ? 1 : -1);
            }
        }
        return score;
    }

    const TriangleMesh& mesh_;
    MeshOrientParams params_;
    RaycastScene scene_;
    double epsilon_ = 0.0;
};

}  // namespace

double TriangleMesh::signed_volume() const {
    double six_volume = 0.0;
    for (const auto& f : faces) {
        six_volume += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]]));
    }
    return six_volume / 6.0;
}

void MeshOrientParams::validate() const {
    if (rays_per_side < 1) {
        throw InputError("rays_per_side", "= " + std::to_string(rays_per_side) + " must be >= 1");
    }
    if (max_voting_faces < 1) {
        throw InputError("max_voting_faces",
                         "= " + std::to_string(max_voting_faces) + " must be >= 1");
    }
}

OrientedMesh orient_faces_outward(const TriangleMesh& mesh, const MeshOrientParams& params) {
    constexpr std::size_t kMinComponentRays = 256;
    params.validate();
    const std::vector<double> area = face_areas(mesh);
    const std::size_t n_faces = mesh.faces.size();
    OrientedMesh out;
    MeshOrientStats& stats = out.stats;
    out.mesh = mesh;

    const FaceGraph graph = build_face_graph(mesh, area, stats);
    // Relative to the stored winding: +1 keep, -1 reverse; 0 for faces that take no part.
    std::vector<signed char> winding(n_faces, 0);
    std::vector<Component> components = consistent_components(graph, winding, stats);
    stats.components = components.size();

    std::vector<signed char> outward(winding);
    std::unique_ptr<FaceVoter> voter;
    for (const Component& part : components) {
        if (!part.open && !part.conflicted) {
            ++stats.closed_components;
            const double volume = component_volume(mesh, part.faces, winding);
            if (volume == 0.0) {
                stats.unresolved_faces += part.faces.size();
                continue;
            }
            if (volume < 0.0) {
                for (const std::size_t f : part.faces)
                    outward[f] = static_cast<signed char>(-winding[f]);
            }
            continue;
        }
        ++stats.open_components;
        if (!voter) voter = std::make_unique<FaceVoter>(mesh, area, params);
        if (!part.conflicted) {
            // One bit for the whole component: an evenly spread subset of faces votes.
            const std::size_t n = part.faces.size();
            const std::size_t voters =
                std::min<std::size_t>(n, static_cast<std::size_t>(params.max_voting_faces));
            std::vector<std::size_t> chosen(voters);
            for (std::size_t i = 0; i < voters; ++i) chosen[i] = part.faces[i * n / voters];
            // A small component casts more rays per face, so that a few unlucky rays cannot
            // decide it.
            const int rays =
                std::max(params.rays_per_side,
                         static_cast<int>((kMinComponentRays + 2 * voters - 1) / (2 * voters)));
            const std::vector<int> votes = voter->vote(chosen, winding, rays);
            double balance = 0.0;
            for (std::size_t i = 0; i < voters; ++i) {
                if (votes[i] == 0) ++stats.undecided_faces;
                balance += area[chosen[i]] * (votes[i] > 0 ? 1.0 : votes[i] < 0 ? -1.0 : 0.0);
            }
            stats.voted_faces += voters;
            if (balance == 0.0) {
                stats.unresolved_faces += n;
            } else if (balance > 0.0) {  // the current winding's normals point inside
                for (const std::size_t f : part.faces)
                    outward[f] = static_cast<signed char>(-winding[f]);
            }
            continue;
        }
        // Non-orientable or inconsistent: every face follows its own vote; ties are resolved
        // from decided neighbours, breadth first.
        const std::vector<int> votes = voter->vote(part.faces, winding, params.rays_per_side);
        stats.voted_faces += part.faces.size();
        std::vector<std::size_t> queue;
        for (std::size_t i = 0; i < part.faces.size(); ++i) {
            const std::size_t f = part.faces[i];
            if (votes[i] == 0) {
                ++stats.undecided_faces;
                outward[f] = 0;
            } else {
                outward[f] = static_cast<signed char>(votes[i] > 0 ? -winding[f] : winding[f]);
                queue.push_back(f);
            }
        }
        for (std::size_t head = 0; head < queue.size(); ++head) {
            const std::size_t f = queue[head];
            for (int k = 0; k < 3; ++k) {
                const std::int64_t g = graph.neighbour[3 * f + k];
                if (g < 0 || outward[static_cast<std::size_t>(g)] != 0) continue;
                outward[static_cast<std::size_t>(g)] = static_cast<signed char>(
                    graph.same_direction[3 * f + k] ? -outward[f] : outward[f]);
                queue.push_back(static_cast<std::size_t>(g));
            }
        }
        for (const std::size_t f : part.faces) {
            if (outward[f] == 0) {
                ++stats.unresolved_faces;
                outward[f] = winding[f];
            }
        }
    }
    for (std::size_t f = 0; f < n_faces; ++f) {
        const std::int64_t twin = graph.twin[f];
        if (twin >= 0) {
            const signed char first = outward[static_cast<std::size_t>(twin)];
            outward[f] = static_cast<signed char>(graph.twin_same[f] ? first : -first);
        }
        if (outward[f] < 0) {
            std::swap(out.mesh.faces[f][1], out.mesh.faces[f][2]);
            ++stats.flipped_faces;
        }
    }
    return out;
}

MeshSample sample_mesh(const TriangleMesh& mesh, const MeshSampleParams& params,
                       const MeshOrientParams& orient) {
    if (params.count < 1) {
        throw InputError("count", "= " + std::to_string(params.count) + " must be >= 1");
    }
    orient.validate();
    const std::vector<double> area = face_areas(mesh);
    MeshSample result;
    std::vector<double> cumulative;
    cumulative.reserve(area.size());
    double total = 0.0;
    std::size_t last_positive = 0;
    for (std::size_t f = 0; f < area.size(); ++f) {
        if (area[f] > 0.0) {
            last_positive = f;
        } else {
            ++result.dropped_faces;
        }
        total += area[f];
        cumulative.push_back(total);
    }
    if (!(total > 0.0)) {
        result.orientation.degenerate_faces = result.dropped_faces;
        return result;
    }
    const OrientedMesh oriented = orient_faces_outward(mesh, orient);
    result.orientation = oriented.stats;

    std::mt19937_64 rng(params.seed);
    SurfacePoints& out = result.points;
    out.positions.reserve(static_cast<std::size_t>(params.count));
    out.normals.reserve(static_cast<std::size_t>(params.count));
    for (int i = 0; i < params.count; ++i) {
        // upper_bound skips zero-area faces: their cumulative value equals the previous one.
        const double target = uniform01(rng) * total;
        std::size_t f = static_cast<std::size_t>(
            std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin());
        // Rounding of target can reach total; the last face with area is then the right one.
        f = std::min(f, last_positive);
        const auto& face = mesh.faces[f];
        const Eigen::Vector3d& a = mesh.vertices[face[0]];
        const Eigen::Vector3d& b = mesh.vertices[face[1]];
        const Eigen::Vector3d& c = mesh.vertices[face[2]];
        // sqrt makes the barycentric point uniform over the triangle's area.
        const double s = std::sqrt(uniform01(rng));
        const double t = uniform01(rng);
        // Offsets from a keep points exactly on axis-aligned faces (zero differences).
        out.positions.push_back(a + (s * (1.0 - t)) * (b - a) + (s * t) * (c - a));
        const double side = oriented.mesh.faces[f] == face ? -1.0 : 1.0;
        out.normals.push_back(side * (b - a).cross(c - a).normalized());
    }
    return result;
}

SurfacePoints sample_mesh_surface(const TriangleMesh& mesh, const MeshSampleParams& params) {
    return sample_mesh(mesh, params).points;
}

}  // namespace fcgrasp
