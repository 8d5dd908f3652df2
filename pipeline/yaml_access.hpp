#pragma once
/// Typed reads of user YAML (pipeline configs, `--set` values). Every read of a value of the wrong
/// kind (a list where a path belongs, a map as a key, `abc` where a number belongs) throws
/// InputError whose subject is the full key ("source.frames[2].depth"), with "line N: " in front
/// when the YAML knows the line, and whose message says what was expected and what was found:
/// "line 3: source.depth: expected a path (string), got a list". Also formats numbers for YAML
/// output in their shortest round-trip form.
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fcgrasp {

/// The 1-based line of `node` in its YAML text, or 0 when unknown: a node made in code, copied
/// by YAML::Clone or parsed from a `--set` value (yaml-cpp gives the last two the mark of a
/// document's first character, which no value of a config has).
int yaml_line(const YAML::Node& node);

/// `key` with "line N: " in front when the line of `node` is known; an InputError subject.
std::string yaml_subject(const YAML::Node& node, const std::string& key);

/// What `node` holds, for messages: "'abc'" for a scalar, "a list", "a map" or "nothing".
std::string yaml_shown(const YAML::Node& node);

/// Throws InputError(yaml_subject(node, key), "expected <expected>, got <yaml_shown(node)>").
[[noreturn]] void throw_wrong_kind(const YAML::Node& node, const std::string& key,
                                   const std::string& expected);

/// The scalar `node` as T (std::string, bool, int, double, std::uint64_t, ...). Throws the
/// wrong-kind error for a list, a map, a null or a scalar that T cannot hold (`-1` as unsigned).
template <class T>
T yaml_scalar(const YAML::Node& node, const std::string& key, const std::string& expected) {
    T value{};
    if (!node.IsDefined() || !node.IsScalar() || !YAML::convert<T>::decode(node, value))
        throw_wrong_kind(node, key, expected);
    return value;
}

/// A file path: a string scalar ("expected a path (string), got a list").
std::string yaml_path(const YAML::Node& node, const std::string& key);

/// The key of a map entry as a name; `map_key` names the map ("grasp", "source.frames[0]").
/// Throws InputError("line N: <map_key>", "expected <expected>, got a map") for a list or map.
std::string yaml_key(const YAML::Node& key_node, const std::string& map_key,
                     const std::string& expected = "a key name (string)");

/// Throws the wrong-kind error unless `node` is a map.
void yaml_require_map(const YAML::Node& node, const std::string& key, const std::string& expected);

/// Throws the wrong-kind error unless `node` is a list.
void yaml_require_list(const YAML::Node& node, const std::string& key, const std::string& expected);

/// A list of numbers; an item that is not a number is named by its index ("source.pose[3]").
std::vector<double> yaml_numbers(const YAML::Node& node, const std::string& key,
                                 const std::string& expected);

/// `value` in the shortest form that reads back to the same double (0.1, 0.004, 1e-06; .inf and
/// .nan for the non-finite), for YAML output.
std::string shortest_number(double value);

/// A YAML scalar holding shortest_number(value): yaml-cpp's own conversion writes 17 significant
/// digits (0.10000000000000001) whatever the emitter's precision.
YAML::Node yaml_number(double value);

/// How yaml_to_json types a scalar.
enum class YamlScalars {
    /// An integer, else a number, else a boolean, else a string; a quoted scalar is a string. For
    /// the provenance block, which records the config as written.
    kTyped,
    /// A number (double) whenever it reads as one, quoted or not, else a string. For intrinsics
    /// files, whose keys are numbers or lists of numbers.
    kNumbers,
};

/// YAML → JSON, for the provenance block and for intrinsics files: maps and sequences as such,
/// null as null, scalars as `scalars` says. Throws YAML::Exception at the key's mark for a map key
/// that is a list or a map.
nlohmann::json yaml_to_json(const YAML::Node& node, YamlScalars scalars = YamlScalars::kTyped);

}  // namespace fcgrasp
