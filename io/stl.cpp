#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "grasp/error.hpp"
#include "io/mesh_builder.hpp"
#include "io/mesh_file.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

using text::is_space;
using text::LineReader;
using text::parse_double;
using text::quote_text;
using text::split_tokens;

// STL stores every triangle's corners separately; sharing equal corners gives an indexed mesh
// whose vertex count means the same as for PLY and OBJ.
class VertexMerger {
  public:
    explicit VertexMerger(MeshBuilder& builder) : builder_(builder) {}

    void add_corner(double x, double y, double z, std::size_t line) {
        Key key{{x + 0.0, y + 0.0, z + 0.0}};  // + 0.0 turns -0 into +0
        const auto [it, inserted] = index_.try_emplace(key, builder_.vertex_count());
        if (inserted) builder_.add_vertex(x, y, z, line);
        builder_.add_index(static_cast<std::int64_t>(it->second));
    }

  private:
    struct Key {
        double v[3];
        bool operator==(const Key& o) const {
            return v[0] == o.v[0] && v[1] == o.v[1] && v[2] == o.v[2];
        }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            std::uint64_t h = 1469598103934665603ULL;
            for (double d : k.v) {
                std::uint64_t bits;
                std::memcpy(&bits, &d, 8);
                h = (h ^ bits) * 1099511628211ULL;
                h ^= h >> 29;
            }
            return static_cast<std::size_t>(h);
        }
    };
    MeshBuilder& builder_;
    std::unordered_map<Key, std::size_t, KeyHash> index_;
};

TriangleMesh load_stl_binary(const std::string& path, std::string_view data, double scale) {
    if (data.size() < 84) {
        throw InputError(path, "is " + std::to_string(data.size()) +
                                   " bytes, too short for a binary STL (80-byte header and "
                                   "4-byte triangle count) and it does not start with 'solid'");
    }
    const auto byte = [&](std::size_t i) {
        return static_cast<std::uint32_t>(static_cast<unsigned char>(data[i]));
    };
    const auto read_u32 = [&](std::size_t at) {
        return byte(at) | (byte(at + 1) << 8) | (byte(at + 2) << 16) | (byte(at + 3) << 24);
    };
    const std::uint64_t n = read_u32(80);
    const std::uint64_t needed = 84 + 50 * n;
    if (data.size() != needed) {
        throw InputError(path, "binary STL header says " + std::to_string(n) +
                                   " triangles, which needs " + std::to_string(needed) +
                                   " bytes, but the file has " + std::to_string(data.size()) +
                                   (data.size() < needed ? " (truncated)" : ""));
    }
    MeshBuilder builder(path, scale);
    VertexMerger merger(builder);
    for (std::uint64_t t = 0; t < n; ++t) {
        const std::size_t base = static_cast<std::size_t>(84 + 50 * t + 12);  // skip the normal
        builder.begin_polygon(0);
        for (int c = 0; c < 3; ++c) {
            float xyz[3];
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t bits =
                    read_u32(base + static_cast<std::size_t>(12 * c + 4 * k));
                std::memcpy(&xyz[k], &bits, 4);
            }
            merger.add_corner(xyz[0], xyz[1], xyz[2], 0);
        }
    }
    return builder.finish();
}

TriangleMesh load_stl_ascii(const std::string& path, std::string_view data, double scale) {
    MeshBuilder builder(path, scale);
    VertexMerger merger(builder);
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    enum class State { kSolid, kFacet, kOuterLoop, kVertex, kEndFacet };
    State state = State::kSolid;
    int corners = 0;
    std::size_t facets = 0;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty()) continue;
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        const std::string_view key = tokens[0];
        const auto expect = [&](const char* what) {
            return InputError(path, where + "expected " + what + ", found " + quote_text(line));
        };
        switch (state) {
            case State::kSolid:
                if (key != "solid") throw expect("'solid'");
                state = State::kFacet;
                break;
            case State::kFacet:
                if (key == "endsolid") {
                    state = State::kSolid;
                } else if (key == "facet" && tokens.size() == 5 && tokens[1] == "normal") {
                    double ignored = 0.0;
                    for (std::size_t k = 2; k < 5; ++k) {
                        if (!parse_double(tokens[k], ignored))
                            throw expect("'facet normal nx ny nz'");
                    }
                    state = State::kOuterLoop;
                } else {
                    throw expect("'facet normal nx ny nz' or 'endsolid'");
                }
                break;
            case State::kOuterLoop:
                if (key != "outer" || tokens.size() != 2 || tokens[1] != "loop") {
                    throw expect("'outer loop'");
                }
                builder.begin_polygon(lines.number());
                corners = 0;
                state = State::kVertex;
                break;
            case State::kVertex:
                if (key == "vertex") {
                    double xyz[3];
                    if (tokens.size() != 4 || !parse_double(tokens[1], xyz[0]) ||
                        !parse_double(tokens[2], xyz[1]) || !parse_double(tokens[3], xyz[2])) {
                        throw expect("'vertex x y z'");
                    }
                    merger.add_corner(xyz[0], xyz[1], xyz[2], lines.number());
                    ++corners;
                } else if (key == "endloop") {
                    if (corners != 3) {
                        throw InputError(path, where + "facet " + std::to_string(facets) + " has " +
                                                   std::to_string(corners) +
                                                   " vertices; STL facets are triangles (3)");
                    }
                    state = State::kEndFacet;
                } else {
                    throw expect("'vertex x y z' or 'endloop'");
                }
                break;
            case State::kEndFacet:
                if (key != "endfacet") throw expect("'endfacet'");
                ++facets;
                state = State::kFacet;
                break;
        }
    }
    if (state != State::kSolid) {
        throw InputError(path, "truncated: the file ends inside solid (after " +
                                   std::to_string(facets) + " complete facets) without 'endsolid'");
    }
    return builder.finish();
}

}  // namespace

TriangleMesh load_stl_mesh(const std::string& path, std::string_view data, double scale) {
    // Binary files may also begin with "solid", so the exact size of a binary layout decides.
    if (data.size() >= 84) {
        const auto byte = [&](std::size_t i) {
            return static_cast<std::uint64_t>(static_cast<unsigned char>(data[i]));
        };
        const std::uint64_t n = byte(80) | (byte(81) << 8) | (byte(82) << 16) | (byte(83) << 24);
        if (data.size() == 84 + 50 * n) return load_stl_binary(path, data, scale);
    }
    std::size_t start = 0;
    while (start < data.size() && is_space(data[start])) ++start;
    if (data.substr(start, 5) == "solid") return load_stl_ascii(path, data, scale);
    return load_stl_binary(path, data, scale);
}

}  // namespace fcgrasp
