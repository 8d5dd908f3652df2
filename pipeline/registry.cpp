#include "pipeline/registry.hpp"

#include <array>
#include <sstream>
#include <string>
#include <type_traits>

#include "filters/complete_symmetry.hpp"
#include "filters/crop_box.hpp"
#include "filters/depth_range.hpp"
#include "filters/estimate_normals.hpp"
#include "filters/orient_normals.hpp"
#include "filters/radius_outlier_removal.hpp"
#include "filters/remove_plane.hpp"
#include "filters/sample.hpp"
#include "filters/segment_objects.hpp"
#include "filters/select_cluster.hpp"
#include "filters/statistical_outlier_removal.hpp"
#include "filters/voxel_downsample.hpp"
#include "grasp/error.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {
namespace {

// Visitors over a stage's Params::visit(v): each key is (name, member, doc); enumerations come
// through v.choice(name, member, parse, print, doc).

template <class T>
struct is_double_array : std::false_type {};
template <std::size_t N>
struct is_double_array<std::array<double, N>> : std::true_type {};

template <class T>
constexpr const char* type_name() {
    if constexpr (std::is_same_v<T, std::string>) return "string";
    if constexpr (std::is_same_v<T, bool>) return "boolean";
    if constexpr (std::is_same_v<T, std::array<double, 3>>) return "[x, y, z]";
    if constexpr (std::is_same_v<T, std::array<double, 2>>) return "[u, v]";
    if constexpr (std::is_integral_v<T>) return "integer";
    return "number";
}

template <class T>
YAML::Node to_yaml(const T& value) {
    if constexpr (is_double_array<T>::value) {
        YAML::Node n;
        for (double v : value) n.push_back(yaml_number(v));
        n.SetStyle(YAML::EmitterStyle::Flow);
        return n;
    } else if constexpr (std::is_floating_point_v<T>) {
        return yaml_number(value);
    } else {
        return YAML::Node(value);
    }
}

template <class T>
void from_yaml(const YAML::Node& n, const std::string& where, T& value) {
    if constexpr (is_double_array<T>::value) {
        if (!n.IsSequence() || n.size() != value.size())
            throw InputError(
                yaml_subject(n, where),
                std::string("expected ") + type_name<T>() + ", got " +
                    (n.IsSequence() ? "a list of " + std::to_string(n.size()) : yaml_shown(n)));
        for (std::size_t i = 0; i < value.size(); ++i)
            value[i] = yaml_scalar<double>(n[i], where + "[" + std::to_string(i) + "]", "a number");
    } else if constexpr (std::is_same_v<T, std::string>) {
        value = yaml_scalar<std::string>(n, where, "a string");
    } else if constexpr (std::is_same_v<T, bool>) {
        value = yaml_scalar<bool>(n, where, "true or false");
    } else {
        value = yaml_scalar<T>(n, where, type_name<T>());
    }
}

/// Lists the keys with their type, default and doc.
struct DocVisitor {
    std::vector<ParamDoc> params;
    template <class T>
    void operator()(const char* name, T& value, const char* doc) {
        YAML::Emitter out;
        out << YAML::Flow << to_yaml(value);
        params.push_back({name, type_name<T>(), out.c_str(), doc});
    }
    template <class E>
    void choice(const char* name, E& value, E (*)(const std::string&), const char* (*print)(E),
                const char* doc) {
        params.push_back({name, "string", print(value), doc});
    }
};

/// Reads one key (`key`, `node`) into the member of that name; `found` says whether one had it.
struct ReadVisitor {
    const std::string& key;
    const YAML::Node& node;
    const std::string& where;
    bool found = false;
    template <class T>
    void operator()(const char* name, T& value, const char*) {
        if (key != name) return;
        from_yaml(node, where, value);
        found = true;
    }
    template <class E>
    void choice(const char* name, E& value, E (*parse)(const std::string&), const char* (*)(E),
                const char*) {
        if (key != name) return;
        value = parse(yaml_scalar<std::string>(node, where, "a string"));
        found = true;
    }
};

/// Writes every key (config.resolved.yaml).
struct WriteVisitor {
    YAML::Node map{YAML::NodeType::Map};
    template <class T>
    void operator()(const char* name, T& value, const char*) {
        map[name] = to_yaml(value);
    }
    template <class E>
    void choice(const char* name, E& value, E (*)(const std::string&), const char* (*print)(E),
                const char*) {
        map[name] = std::string(print(value));
    }
};

template <class P>
std::string known_keys() {
    P defaults{};
    DocVisitor d;
    defaults.visit(d);
    std::string known;
    for (const ParamDoc& p : d.params) known += (known.empty() ? "" : ", ") + p.name;
    return known;
}

/// A stage type S (Stage<S> with S::Params, S::kName, S::kDoc) behind the type-erased
/// interface.
template <class S>
class Erased : public PipelineStage {
  public:
    explicit Erased(typename S::Params params)
        : name_(S::kName), params_(params), stage_(params_) {}
    const std::string& name() const override { return name_; }
    StageContract contract() const override { return stage_.contract(); }
    YAML::Node resolved() const override {
        typename S::Params copy = params_;
        WriteVisitor w;
        copy.visit(w);
        return w.map;
    }
    void run(Cloud& cloud, PipelineContext& context, StageReport& report) const override {
        stage_.run_in_place(cloud, context, report);
    }

  private:
    std::string name_;
    typename S::Params params_;
    S stage_;
};

template <class S>
std::unique_ptr<PipelineStage> make(const YAML::Node& node) {
    using P = typename S::Params;
    const std::string stage = S::kName;
    P params{};
    if (node && !node.IsNull()) {
        if (!node.IsMap())
            throw InputError(stage,
                             "parameters must be a map of key: value, got " + yaml_shown(node));
        for (const auto& kv : node) {
            const std::string key = yaml_key(kv.first, stage, "a parameter name (string)");
            const std::string where = stage + "." + key;
            ReadVisitor r{key, kv.second, where};
            params.visit(r);
            if (!r.found)
                throw InputError(stage,
                                 "unknown key '" + key + "'; known keys: " + known_keys<P>());
        }
    }
    params.validate();
    return std::make_unique<Erased<S>>(params);
}

struct Entry {
    StageDoc doc;
    std::unique_ptr<PipelineStage> (*make)(const YAML::Node&);
};

template <class S>
Entry entry() {
    Entry e;
    e.doc.name = S::kName;
    e.doc.doc = S::kDoc;
    typename S::Params defaults{};
    e.doc.contract = S(defaults).contract();
    DocVisitor d;
    defaults.visit(d);
    e.doc.params = std::move(d.params);
    e.make = &make<S>;
    return e;
}

/// Every stage, in the order of the documentation: adding a stage is one line here.
const std::vector<Entry>& registry() {
    static const std::vector<Entry> entries = {
        entry<CropBox>(),
        entry<DepthRange>(),
        entry<StatisticalOutlierRemoval>(),
        entry<RadiusOutlierRemoval>(),
        entry<RemovePlane>(),
        entry<SelectCluster>(),
        entry<SegmentObjects>(),
        entry<VoxelDownsample>(),
        entry<Sample>(),
        entry<EstimateNormals>(),
        entry<OrientNormals>(),
        entry<CompleteSymmetry>(),
    };
    return entries;
}

}  // namespace

std::unique_ptr<PipelineStage> make_stage(const std::string& name, const YAML::Node& params) {
    for (const Entry& e : registry())
        if (e.doc.name == name) return e.make(params);
    std::string known;
    for (const Entry& e : registry()) known += (known.empty() ? "" : ", ") + e.doc.name;
    throw InputError(name, "unknown stage; known stages: " + known);
}

const std::vector<StageDoc>& stage_docs() {
    static const std::vector<StageDoc> docs = [] {
        std::vector<StageDoc> d;
        for (const Entry& e : registry()) d.push_back(e.doc);
        return d;
    }();
    return docs;
}

}  // namespace fcgrasp
