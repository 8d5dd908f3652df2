#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "io/mesh_builder.hpp"
#include "io/mesh_file.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

using text::LineReader;
using text::parse_double;
using text::parse_int;
using text::quote_text;
using text::split_tokens;

TriangleMesh load_obj_mesh(const std::string& path, std::string_view data, double scale) {
    MeshBuilder builder(path, scale, 1);
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty() || tokens[0].front() == '#') continue;
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        if (tokens[0] == "v") {
            // x y z, optionally followed by w or by r g b (a common extension).
            if (tokens.size() < 4 || tokens.size() > 8) {
                throw InputError(path, where + "expected 'v x y z', found " + quote_text(line));
            }
            double xyz[3];
            for (std::size_t k = 1; k < tokens.size(); ++k) {
                double value = 0.0;
                if (!parse_double(tokens[k], value)) {
                    throw InputError(path, where + quote_text(tokens[k]) +
                                               " is not a number in vertex line " +
                                               quote_text(line));
                }
                if (k <= 3) xyz[k - 1] = value;
            }
            builder.add_vertex(xyz[0], xyz[1], xyz[2], lines.number());
        } else if (tokens[0] == "f") {
            const std::size_t face = builder.polygon_count() + 1;
            if (tokens.size() < 4) {
                throw InputError(path, where + "face " + std::to_string(face) + " has " +
                                           std::to_string(tokens.size() - 1) +
                                           " vertices; a face needs at least 3");
            }
            builder.begin_polygon(lines.number());
            for (std::size_t k = 1; k < tokens.size(); ++k) {
                // v, v/vt, v//vn or v/vt/vn: only the position index matters here.
                const std::string_view token = tokens[k];
                const std::string_view first = token.substr(0, token.find('/'));
                std::int64_t index = 0;
                if (!parse_int(first, index) || index == 0) {
                    throw InputError(path, where + "face " + std::to_string(face) + ": " +
                                               quote_text(token) +
                                               " is not a vertex reference (1-based index, or "
                                               "negative relative to the last vertex)");
                }
                if (index < 0) {
                    const auto defined = static_cast<std::int64_t>(builder.vertex_count());
                    if (-index > defined) {
                        throw InputError(
                            path, where + "face " + std::to_string(face) + " index " +
                                      std::to_string(index) + " refers before the first vertex (" +
                                      std::to_string(defined) + " vertices defined so far)");
                    }
                    builder.add_index(defined + index);
                } else {
                    builder.add_index(index - 1);
                }
            }
        }
        // Other statements (vn, vt, g, o, s, usemtl, mtllib, l, ...) carry nothing we use.
    }
    return builder.finish();
}

}  // namespace fcgrasp
