#include "pipeline/batch_manifest.hpp"

#include <glob.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <sstream>
#include <utility>

#include "grasp/error.hpp"
#include "io/text_lines.hpp"
#include "pipeline/provenance.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

using Options = std::vector<std::pair<std::string, std::string>>;

const char* const kOptionHelp =
    "an item takes id, intrinsics, depth_scale, units, count, pick_pixel, pick_point, "
    "object_mask, max_objects, or a KEY override like grasp.half_angle_deg";

/// Builds items from one manifest entry: a path or glob with its options.
class ManifestBuilder {
  public:
    ManifestBuilder(std::string path, std::string base_dir)
        : path_(std::move(path)), base_(std::move(base_dir)) {}

    std::string where(std::size_t line) const { return path_ + ":" + std::to_string(line); }

    void add(const std::string& pattern, const Options& options, std::size_t line) {
        const std::string at = where(line);
        if (pattern.empty()) throw InputError(at, "the item has no path");
        BatchItem item;
        item.where = at;
        std::string explicit_id, written;
        bool count_given = false;
        for (const auto& [key, value] : options) {
            set_option(item, key, value, at, explicit_id, count_given);
            if (key != "id") written += " " + key + "=" + value;
        }
        const bool glob = pattern.find_first_of("*?[") != std::string::npos;
        std::vector<std::string> matches = glob ? expand(pattern, at) : std::vector{pattern};
        if (!explicit_id.empty() && matches.size() > 1)
            throw InputError(at, "an id names one item, and the glob '" + pattern + "' matches " +
                                     std::to_string(matches.size()) + " files");
        for (const std::string& m : matches) {
            BatchItem it = item;
            const fs::path given(m);
            it.input =
                (given.is_absolute() ? given : fs::path(base_) / given).lexically_normal().string();
            if (is_pipeline_config(it.input) &&
                (!it.defaults.intrinsics.empty() || !it.defaults.units.empty() ||
                 it.defaults.depth_units_per_m > 0 || count_given))
                throw InputError(at,
                                 "intrinsics, depth_scale, units and count apply to a scan, "
                                 "mesh or depth image, not to the config '" +
                                     m + "'; set them in its source");
            it.id = explicit_id.empty() ? given.lexically_normal().string() + written : explicit_id;
            const auto [seen, fresh] = lines_.emplace(it.id, line);
            if (!fresh)
                throw InputError(at, "the item '" + it.id + "' is already listed at line " +
                                         std::to_string(seen->second) +
                                         "; drop one, or give one an id");
            it.index = items_.size();
            items_.push_back(std::move(it));
        }
    }

    BatchManifest finish() {
        if (items_.empty()) throw InputError(path_, "lists no items");
        std::vector<std::string> ids, paths;
        for (const BatchItem& it : items_) {
            ids.push_back(it.id);
            paths.push_back(it.input);
        }
        const std::vector<std::string> names = batch_item_names(ids, paths);
        for (std::size_t i = 0; i < items_.size(); ++i) items_[i].name = names[i];
        return {path_, std::move(items_)};
    }

  private:
    void set_option(BatchItem& item, const std::string& key, const std::string& value,
                    const std::string& at, std::string& explicit_id, bool& count_given) {
        const std::string subject = at + ": " + key;
        if (value.empty()) throw InputError(subject, "has no value; " + std::string(kOptionHelp));
        if (key.find('.') != std::string::npos) {
            item.overrides.push_back(key + "=" + value);
        } else if (key == "id") {
            explicit_id = value;
        } else if (key == "intrinsics") {
            const fs::path p(value);
            item.defaults.intrinsics =
                (p.is_absolute() ? p : fs::path(base_) / p).lexically_normal().string();
        } else if (key == "units") {
            if (value != "m" && value != "mm")
                throw InputError(subject, "= '" + value + "' must be m or mm");
            item.defaults.units = value;
        } else if (key == "count") {
            std::int64_t n = 0;
            if (!text::parse_int(value, n) || n < 4)
                throw InputError(subject, "= '" + value + "' must be an integer >= 4");
            item.defaults.count = static_cast<int>(n);
            count_given = true;
        } else if (key == "pick_pixel" || key == "pick_point" || key == "object_mask" ||
                   key == "max_objects") {
            // The objects named, as fcgrasp run --pick-pixel, --pick-point, --object-mask and
            // --max-objects.
            ObjectChoice c;
            if (key == "pick_pixel") c.pick_pixel = value;
            if (key == "pick_point") c.pick_point = value;
            if (key == "object_mask") {
                const fs::path p(value);
                c.object_mask =
                    (p.is_absolute() ? p : fs::path(base_) / p).lexically_normal().string();
            }
            if (key == "max_objects") {
                std::int64_t n = 0;
                if (!text::parse_int(value, n) || n < 1)
                    throw InputError(subject, "= '" + value + "' must be an integer >= 1");
                c.max_objects = static_cast<int>(n);
            }
            try {
                for (std::string& a : object_choice_overrides(c))
                    item.overrides.push_back(std::move(a));
            } catch (const InputError& e) {
                throw InputError(subject, e.message());
            }
        } else if (key == "depth_scale") {
            double s = 0;
            if (!text::parse_double(value, s) || !(s > 0))
                throw InputError(subject, "= '" + value + "' must be a number > 0");
            item.defaults.depth_units_per_m = s;
        } else {
            throw InputError(at, "unknown option '" + key + "'; " + kOptionHelp);
        }
    }

    /// The glob's matches (files only), sorted, as paths like the pattern (relative stays
    /// relative to the manifest's folder).
    std::vector<std::string> expand(const std::string& pattern, const std::string& at) const {
        const fs::path p(pattern);
        const std::string full = (p.is_absolute() ? p : fs::path(base_) / p).string();
        glob_t g{};
        const int rc = ::glob(full.c_str(), 0, nullptr, &g);
        std::vector<std::string> out;
        for (std::size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) {
            const fs::path match(g.gl_pathv[i]);
            std::error_code ec;
            if (!fs::is_regular_file(match, ec)) continue;
            out.push_back(p.is_absolute() ? match.string()
                                          : match.lexically_relative(base_).string());
        }
        ::globfree(&g);
        if (out.empty())
            throw InputError(
                at, "the glob '" + pattern + "' matches no file (relative to " + base_ + ")");
        return out;
    }

    std::string path_, base_;
    std::vector<BatchItem> items_;
    std::map<std::string, std::size_t> lines_;  ///< id → its manifest line
};

std::string trim(const std::string& s) {
    std::size_t b = 0, e = s.size();
    while (b < e && text::is_space(s[b])) ++b;
    while (e > b && text::is_space(s[e - 1])) --e;
    return s.substr(b, e - b);
}

/// KEY=VALUE → (KEY, VALUE); throws naming the line when there is no '='.
std::pair<std::string, std::string> split_option(const std::string& token, const std::string& at) {
    const std::size_t eq = token.find('=');
    if (eq == std::string::npos || eq == 0)
        throw InputError(at, "'" + token + "' is not OPTION=VALUE; " + kOptionHelp);
    return {token.substr(0, eq), token.substr(eq + 1)};
}

void parse_text(const std::string& text, ManifestBuilder& b) {
    std::istringstream in(text);
    std::size_t line_no = 0;
    std::vector<std::string_view> tokens;
    for (std::string line; std::getline(in, line);) {
        ++line_no;
        // '#' starts a comment at the start of a line or after white space (a file name may hold
        // one).
        for (std::size_t i = 0; i < line.size(); ++i)
            if (line[i] == '#' && (i == 0 || text::is_space(line[i - 1]))) {
                line.resize(i);
                break;
            }
        text::split_tokens(line, tokens);
        if (tokens.empty()) continue;
        Options options;
        for (std::size_t i = 1; i < tokens.size(); ++i)
            options.push_back(split_option(std::string(tokens[i]), b.where(line_no)));
        b.add(std::string(tokens[0]), options, line_no);
    }
}

/// A YAML value as override text: scalars as written, lists and maps in flow style.
std::string yaml_value_text(const YAML::Node& n) {
    if (n.IsScalar()) return n.Scalar();
    YAML::Emitter e;
    e << YAML::Flow << n;
    return e.c_str();
}

void parse_yaml(const std::string& text, ManifestBuilder& b, const std::string& path) {
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        throw InputError(b.where(e.mark.line + 1), "not valid YAML: " + e.msg);
    }
    YAML::Node items = root;
    if (root.IsMap()) {
        for (const auto& kv : root)
            if (kv.first.as<std::string>() != "items")
                throw InputError(b.where(kv.first.Mark().line + 1),
                                 "unknown key '" + kv.first.as<std::string>() +
                                     "'; a YAML manifest is a list of items or a map with items:");
        items = root["items"];
    }
    if (!items || !items.IsSequence())
        throw InputError(path,
                         "a YAML manifest is a list of items (a path, or a map with path:), or a "
                         "map with items: holding that list; is this a pipeline config? (give "
                         "it to fcgrasp run, or list it in a manifest)");
    for (const YAML::Node& entry : items) {
        const std::size_t line = entry.Mark().line + 1;
        if (entry.IsScalar()) {
            b.add(entry.Scalar(), {}, line);
            continue;
        }
        if (!entry.IsMap())
            throw InputError(b.where(line), "an item is a path or a map with path:");
        std::string item_path;
        Options options;
        for (const auto& kv : entry) {
            const std::string key = kv.first.as<std::string>();
            if (key == "path") {
                if (!kv.second.IsScalar()) throw InputError(b.where(line), "path: is not a string");
                item_path = kv.second.Scalar();
            } else if (key == "set") {
                if (!kv.second.IsMap())
                    throw InputError(b.where(kv.second.Mark().line + 1),
                                     "set: is a map of KEY: VALUE like {grasp.depth: 3}");
                for (const auto& o : kv.second)
                    options.emplace_back(o.first.as<std::string>(), yaml_value_text(o.second));
            } else {
                if (!kv.second.IsScalar())
                    throw InputError(b.where(kv.second.Mark().line + 1),
                                     key + ": is not a single value");
                options.emplace_back(key, kv.second.Scalar());
            }
        }
        b.add(item_path, options, line);
    }
}

/// One CSV record's fields (RFC 4180 quoting within a line); throws for an open quote.
std::vector<std::string> csv_fields(const std::string& line, const std::string& at) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                fields.back() += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                fields.back() += c;
            }
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            fields.emplace_back();
        } else if (c != '\r') {
            fields.back() += c;
        }
    }
    if (quoted) throw InputError(at, "a quoted field is not closed on its line");
    for (std::string& f : fields) f = trim(f);
    return fields;
}

void parse_csv(const std::string& text, ManifestBuilder& b) {
    std::istringstream in(text);
    std::size_t line_no = 0;
    std::vector<std::string> header;
    std::size_t path_column = 0;
    for (std::string line; std::getline(in, line);) {
        ++line_no;
        if (trim(line).empty() || trim(line)[0] == '#') continue;
        const std::vector<std::string> fields = csv_fields(line, b.where(line_no));
        if (header.empty()) {
            header = fields;
            const auto p = std::find(header.begin(), header.end(), "path");
            if (p == header.end())
                throw InputError(b.where(line_no),
                                 "the header row has no 'path' column; columns: path, id, "
                                 "intrinsics, depth_scale, units, count, or KEY overrides");
            path_column = static_cast<std::size_t>(p - header.begin());
            for (const std::string& h : header)
                if (h != "path" && h != "id" && h != "intrinsics" && h != "depth_scale" &&
                    h != "units" && h != "count" && h != "pick_pixel" && h != "pick_point" &&
                    h != "object_mask" && h != "max_objects" && h.find('.') == std::string::npos)
                    throw InputError(b.where(line_no),
                                     "unknown column '" + h + "'; " + kOptionHelp);
            continue;
        }
        if (fields.size() != header.size())
            throw InputError(b.where(line_no), "has " + std::to_string(fields.size()) +
                                                   " fields and the header " +
                                                   std::to_string(header.size()));
        Options options;
        for (std::size_t i = 0; i < fields.size(); ++i)
            if (i != path_column && !fields[i].empty()) options.emplace_back(header[i], fields[i]);
        b.add(fields[path_column], options, line_no);
    }
}

std::string sanitized_stem(const std::string& path) {
    std::string stem = fs::path(path).stem().string();
    for (char& c : stem)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-')
            c = '_';
    // A leading dot would hide the folder (and clash with the runs' temporary folders).
    if (stem.empty() || stem[0] == '.') stem = "_" + stem;
    return stem;
}

}  // namespace

std::vector<std::string> batch_item_names(const std::vector<std::string>& ids,
                                          const std::vector<std::string>& paths) {
    std::vector<std::string> names;
    std::map<std::string, int> uses;
    const auto key = [](std::string s) {
        // Case-insensitive: milk.pcd and Milk.pcd must not share a folder on macOS' file system.
        for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        return s;
    };
    for (const std::string& p : paths) ++uses[key(sanitized_stem(p))];
    for (std::size_t i = 0; i < paths.size(); ++i) {
        std::string name = sanitized_stem(paths[i]);
        if (uses[key(name)] > 1) name += "-" + sha256_text(ids[i]).substr(0, 8);
        names.push_back(name);
    }
    return names;
}

BatchManifest parse_batch_manifest(const std::string& text, const std::string& format,
                                   const std::string& path, const std::string& base_dir) {
    ManifestBuilder b(path, base_dir);
    if (format == "yaml")
        parse_yaml(text, b, path);
    else if (format == "csv")
        parse_csv(text, b);
    else
        parse_text(text, b);
    return b.finish();
}

BatchManifest load_batch_manifest(const std::string& path) {
    const std::string text = text::read_whole_file(path, "a batch manifest (text, YAML or CSV)");
    const std::string ext = text::lower_extension(path);
    const std::string format = is_pipeline_config(path) ? "yaml" : ext == ".csv" ? "csv" : "text";
    const std::string base = fs::absolute(path).parent_path().lexically_normal().string();
    return parse_batch_manifest(text, format, path, base);
}

BatchShard parse_batch_shard(const std::string& text) {
    const std::size_t slash = text.find('/');
    std::int64_t i = -1, n = 0;
    if (slash == std::string::npos || !text::parse_int(text.substr(0, slash), i) ||
        !text::parse_int(text.substr(slash + 1), n) || n < 1 || i < 0 || i >= n)
        throw InputError("--shard", "'" + text +
                                        "' must be I/N with N >= 1 and I from 0 to N-1, e.g. "
                                        "0/4");
    return {static_cast<std::size_t>(i), static_cast<std::size_t>(n)};
}

std::size_t batch_shard_of(const std::string& item_id, std::size_t count) {
    const std::uint64_t h = std::stoull(sha256_text(item_id).substr(0, 16), nullptr, 16);
    return static_cast<std::size_t>(h % count);
}

std::vector<BatchItem> batch_shard_items(const BatchManifest& manifest, BatchShard shard) {
    std::vector<BatchItem> items;
    for (const BatchItem& it : manifest.items)
        if (batch_shard_of(it.id, shard.count) == shard.index) items.push_back(it);
    return items;
}

RunInput batch_run_input(const BatchItem& item, const std::vector<std::string>& batch_overrides) {
    RunInput in;
    in.input = item.input;
    in.overrides = batch_overrides;
    in.overrides.insert(in.overrides.end(), item.overrides.begin(), item.overrides.end());
    in.defaults = item.defaults;
    return in;
}

}  // namespace fcgrasp
