#pragma once
/// Triangle meshes (used by the mesh source and by the ray-casting stages): the indexed mesh,
/// orienting faces outward (signed volume for closed parts, ray casting for open ones) and
/// uniform area sampling with inward normals. Loading from files is in io/mesh_file.hpp.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "grasp/types.hpp"

namespace fcgrasp {

struct TriangleMesh {
    std::vector<Eigen::Vector3d> vertices;            ///< metres
    std::vector<std::array<std::uint32_t, 3>> faces;  ///< indices into vertices
    /// Signed volume (divergence theorem); > 0 when the winding makes face normals point outward.
    double signed_volume() const;
};

struct MeshOrientParams {
    /// Rays cast from a voting face's centroid into each side (cosine-distributed around +n and
    /// around −n); >= 1. A component with few faces casts more, at least 256 rays in all.
    int rays_per_side = 7;
    /// Faces that cast rays per open, consistently wound component (an evenly spread subset of a
    /// larger one; the component's side is one bit); >= 1. Inconsistent components vote per face.
    int max_voting_faces = 2048;
    std::uint64_t seed = 1;  ///< ray directions; the same seed casts the same rays
    /// Throws InputError("rays_per_side" / "max_voting_faces", ...) for values < 1.
    void validate() const;
};

/// What orient_faces_outward found and did. Edges are counted after welding vertices with equal
/// coordinates; zero-area and duplicate faces take no part.
struct MeshOrientStats {
    std::size_t degenerate_faces = 0;    ///< zero-area faces, left as stored
    std::size_t duplicate_faces = 0;     ///< faces on the same corners as an earlier one: follow it
    std::size_t components = 0;          ///< parts connected across edges shared by two faces
    std::size_t closed_components = 0;   ///< no boundary: decided by their signed volume
    std::size_t open_components = 0;     ///< decided by ray casting
    std::size_t boundary_edges = 0;      ///< edges of one face (the rims of openings)
    std::size_t non_manifold_edges = 0;  ///< edges of three faces or more; never crossed
    std::size_t winding_conflicts = 0;   ///< shared edges whose faces cannot agree (non-orientable)
    std::size_t flipped_faces = 0;       ///< faces whose winding was reversed
    std::size_t voted_faces = 0;         ///< faces that cast rays
    std::size_t undecided_faces = 0;     ///< voting faces whose rays tied
    /// Faces whose side nothing decided (a tied component, or no decided face in reach), left
    /// with their component's consistent winding, or as stored.
    std::size_t unresolved_faces = 0;
};

struct OrientedMesh {
    TriangleMesh mesh;  ///< same vertices and faces, some faces' windings reversed
    MeshOrientStats stats;
};

/// Rewinds faces so that every face's normal (v1 − v0) × (v2 − v0) points OUT of the object;
/// stored vertex normals play no part.
///  1. Faces are made to agree with their neighbours across every edge shared by exactly two
///     faces (breadth first), giving connected components of consistent winding. A face on the
///     same corners as an earlier one (a duplicate) takes that face's side.
///  2. A closed component (no boundary, non-manifold or conflicting edge) is outward when its
///     signed volume is positive; each closed component is taken as an outer shell.
///  3. An open component is decided by ray casting (Embree): from each voting face's centroid,
///     `rays_per_side` rays into each side; a ray crossing the mesh an odd number of times votes
///     its side inside, an even number (escaping included) outside; hits nearer than 1e-4 of the
///     mesh's size (plus its distance from the origin) to the centroid are not counted, so that
///     overlapping patches do not vote. The faces' votes, weighted by area, decide the component.
///     Where the winding conflicts, each face follows its own vote, and faces whose vote tied take
///     their side from decided neighbours.
/// Throws InputError("mesh", ...) for faces indexing past the vertex list or non-finite vertices,
/// and InputError(<parameter>, ...) for bad params.
OrientedMesh orient_faces_outward(const TriangleMesh& mesh, const MeshOrientParams& params = {});

struct MeshSampleParams {
    int count = 1200;        ///< number of points, >= 1
    std::uint64_t seed = 1;  ///< a new sample per seed
};

/// A sample and what the sampler saw.
struct MeshSample {
    SurfacePoints points;           ///< `count` points, or none when no face has area
    std::size_t dropped_faces = 0;  ///< zero-area faces, never chosen
    MeshOrientStats orientation;    ///< how the faces' sides were decided
};

/// Points uniformly distributed by area (face chosen by area, uniform barycentric point), each with
/// the unit normal of its face pointing INTO the object, the side decided by orient_faces_outward
/// (closed parts by signed volume, open parts by ray casting). Zero-area faces are never chosen and
/// are counted in `dropped_faces`; a mesh without faces of positive area (or without faces) is
/// valid but degenerate and gives zero points. Throws InputError("count", ...) for count < 1 and
/// InputError("mesh", ...) for faces indexing past the vertex list or a non-finite face area.
/// `orient` says how open meshes are oriented.
MeshSample sample_mesh(const TriangleMesh& mesh, const MeshSampleParams& params,
                       const MeshOrientParams& orient = {});

/// sample_mesh(mesh, params).points.
SurfacePoints sample_mesh_surface(const TriangleMesh& mesh, const MeshSampleParams& params);

}  // namespace fcgrasp
