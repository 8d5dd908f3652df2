#include "pipeline/yaml_access.hpp"

#include <charconv>
#include <cmath>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

int yaml_line(const YAML::Node& node) {
    if (!node.IsDefined()) return 0;
    const YAML::Mark mark = node.Mark();
    if (mark.line < 0) return 0;
    if (mark.pos == 0 && mark.line == 0 && mark.column == 0) return 0;
    return mark.line + 1;
}

std::string yaml_subject(const YAML::Node& node, const std::string& key) {
    const int line = yaml_line(node);
    return line > 0 ? "line " + std::to_string(line) + ": " + key : key;
}

std::string yaml_shown(const YAML::Node& node) {
    if (!node.IsDefined()) return "nothing";
    if (node.IsScalar()) return "'" + node.Scalar() + "'";
    return node.IsSequence() ? "a list" : node.IsMap() ? "a map" : "nothing";
}

void throw_wrong_kind(const YAML::Node& node, const std::string& key, const std::string& expected) {
    throw InputError(yaml_subject(node, key), "expected " + expected + ", got " + yaml_shown(node));
}

std::string yaml_path(const YAML::Node& node, const std::string& key) {
    return yaml_scalar<std::string>(node, key, "a path (string)");
}

std::string yaml_key(const YAML::Node& key_node, const std::string& map_key,
                     const std::string& expected) {
    if (!key_node.IsDefined() || !key_node.IsScalar())
        throw_wrong_kind(key_node, map_key, expected);
    return key_node.Scalar();
}

void yaml_require_map(const YAML::Node& node, const std::string& key, const std::string& expected) {
    if (!node.IsDefined() || !node.IsMap()) throw_wrong_kind(node, key, expected);
}

void yaml_require_list(const YAML::Node& node, const std::string& key,
                       const std::string& expected) {
    if (!node.IsDefined() || !node.IsSequence()) throw_wrong_kind(node, key, expected);
}

std::vector<double> yaml_numbers(const YAML::Node& node, const std::string& key,
                                 const std::string& expected) {
    yaml_require_list(node, key, expected);
    std::vector<double> values;
    for (std::size_t i = 0; i < node.size(); ++i)
        values.push_back(
            yaml_scalar<double>(node[i], key + "[" + std::to_string(i) + "]", "a number"));
    return values;
}

std::string shortest_number(double value) {
    if (std::isnan(value)) return ".nan";
    if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
    return number_text(value);
}

YAML::Node yaml_number(double value) { return YAML::Node(shortest_number(value)); }

nlohmann::json yaml_to_json(const YAML::Node& node, YamlScalars scalars) {
    using nlohmann::json;
    if (!node || node.IsNull()) return nullptr;
    if (node.IsMap()) {
        json o = json::object();
        for (const auto& kv : node) {
            if (!kv.first.IsScalar()) {
                throw YAML::Exception(kv.first.Mark(), "a key is a list or a map, not a name");
            }
            o[kv.first.Scalar()] = yaml_to_json(kv.second, scalars);
        }
        return o;
    }
    if (node.IsSequence()) {
        json a = json::array();
        for (const auto& item : node) a.push_back(yaml_to_json(item, scalars));
        return a;
    }
    const std::string s = node.Scalar();
    double d = 0.0;
    if (scalars == YamlScalars::kNumbers) {
        if (YAML::convert<double>::decode(node, d)) return d;
        return s;
    }
    if (node.Tag() == "!") return s;  // quoted in the YAML: a string
    long long i = 0;
    bool b = false;
    if (YAML::convert<long long>::decode(node, i)) return i;
    if (YAML::convert<double>::decode(node, d)) return d;
    if (YAML::convert<bool>::decode(node, b)) return b;
    return s;
}

}  // namespace fcgrasp
