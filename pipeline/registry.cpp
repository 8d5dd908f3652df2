#include "pipeline/registry.hpp"

#include <functional>
#include <sstream>

#include "filters/crop_box.hpp"
#include "filters/depth_range.hpp"
#include "filters/estimate_normals.hpp"
#include "filters/orient_normals.hpp"
#include "filters/radius_outlier_removal.hpp"
#include "filters/remove_plane.hpp"
#include "filters/sample.hpp"
#include "filters/select_cluster.hpp"
#include "filters/statistical_outlier_removal.hpp"
#include "filters/voxel_downsample.hpp"
#include "grasp/error.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {
namespace {

/// One YAML key of a stage's Params: how to read it, write it back, and document it.
template <class P>
struct Field {
    std::string name, type, doc;
    std::function<void(P&, const YAML::Node&, const std::string& where)> read;
    std::function<YAML::Node(const P&)> write;
};

template <class P, class T>
Field<P> number(const char* name, T P::*member, const char* doc) {
    const char* type = std::is_integral_v<T> ? "integer" : "number";
    return {name, type, doc,
            [member, type](P& p, const YAML::Node& n, const std::string& where) {
                p.*member = yaml_scalar<T>(n, where, type);
            },
            [member](const P& p) {
                if constexpr (std::is_floating_point_v<T>)
                    return yaml_number(p.*member);
                else
                    return YAML::Node(p.*member);
            }};
}

template <class P>
Field<P> text(const char* name, std::string P::*member, const char* doc) {
    return {name, "string", doc,
            [member](P& p, const YAML::Node& n, const std::string& where) {
                p.*member = yaml_scalar<std::string>(n, where, "a string");
            },
            [member](const P& p) { return YAML::Node(p.*member); }};
}

template <class P>
Field<P> point3(const char* name, std::array<double, 3> P::*member, const char* doc) {
    return {name, "[x, y, z]", doc,
            [member](P& p, const YAML::Node& n, const std::string& where) {
                if (!n.IsSequence() || n.size() != 3)
                    throw InputError(yaml_subject(n, where),
                                     "expected [x, y, z], got " +
                                         (n.IsSequence() ? "a list of " + std::to_string(n.size())
                                                         : yaml_shown(n)));
                for (int i = 0; i < 3; ++i)
                    (p.*member)[i] = yaml_scalar<double>(
                        n[i], where + "[" + std::to_string(i) + "]", "a number");
            },
            [member](const P& p) {
                YAML::Node n;
                for (double v : p.*member) n.push_back(yaml_number(v));
                n.SetStyle(YAML::EmitterStyle::Flow);
                return n;
            }};
}

template <class P, class E>
Field<P> choice(const char* name, E P::*member, E (*parse)(const std::string&),
                const char* (*print)(E), const char* doc) {
    return {name, "string", doc,
            [member, parse](P& p, const YAML::Node& n, const std::string& where) {
                p.*member = parse(yaml_scalar<std::string>(n, where, "a string"));
            },
            [member, print](const P& p) { return YAML::Node(std::string(print(p.*member))); }};
}

/// A stage type S (with S::Params, S::kName, S::contract(), S(params), S::run) behind the
/// type-erased interface.
template <class S>
class Erased : public PipelineStage {
  public:
    Erased(typename S::Params params, std::vector<Field<typename S::Params>> fields)
        : name_(S::kName), params_(params), fields_(std::move(fields)), stage_(params_) {}
    const std::string& name() const override { return name_; }
    StageContract contract() const override { return stage_.contract(); }
    YAML::Node resolved() const override {
        YAML::Node n(YAML::NodeType::Map);
        for (const auto& f : fields_) n[f.name] = f.write(params_);
        return n;
    }
    void run(Cloud& cloud, PipelineContext& context, StageReport& report) const override {
        stage_.run_in_place(cloud, context, report);
    }

  private:
    std::string name_;
    typename S::Params params_;
    std::vector<Field<typename S::Params>> fields_;
    S stage_;
};

struct Entry {
    StageDoc doc;
    std::function<std::unique_ptr<PipelineStage>(const YAML::Node&)> make;
};

template <class S>
Entry entry(const char* doc, std::vector<Field<typename S::Params>> fields) {
    using P = typename S::Params;
    Entry e;
    e.doc.name = S::kName;
    e.doc.doc = doc;
    e.doc.contract = S(typename S::Params{}).contract();
    const P defaults{};
    for (const auto& f : fields) {
        YAML::Emitter out;
        out << YAML::Flow << f.write(defaults);
        e.doc.params.push_back({f.name, f.type, out.c_str(), f.doc});
    }
    e.make = [fields](const YAML::Node& node) -> std::unique_ptr<PipelineStage> {
        const std::string stage = S::kName;
        P params{};
        if (node && !node.IsNull()) {
            if (!node.IsMap())
                throw InputError(stage,
                                 "parameters must be a map of key: value, got " + yaml_shown(node));
            for (const auto& kv : node) {
                const std::string key = yaml_key(kv.first, stage, "a parameter name (string)");
                const Field<P>* field = nullptr;
                for (const auto& f : fields)
                    if (f.name == key) field = &f;
                if (!field) {
                    std::string known;
                    for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f.name;
                    throw InputError(stage, "unknown key '" + key + "'; known keys: " + known);
                }
                field->read(params, kv.second, stage + "." + key);
            }
        }
        params.validate();
        return std::make_unique<Erased<S>>(params, fields);
    };
    return e;
}

const std::vector<Entry>& registry() {
    static const std::vector<Entry> entries = [] {
        std::vector<Entry> r;
        using CB = CropBoxParams;
        r.push_back(
            entry<CropBox>("keep the points inside an axis-aligned box (world frame)",
                           {point3<CB>("min", &CB::min, "box corner, metres"),
                            point3<CB>("max", &CB::max, "opposite box corner, metres, > min")}));
        using DR = DepthRangeParams;
        r.push_back(entry<DepthRange>(
            "keep the points whose depth along their camera's optical axis (z) lies "
            "in [min, max]; the straight-line range from the sensor when only its "
            "position is known (PCD VIEWPOINT)",
            {number<DR>("min", &DR::min, "nearest kept depth, metres, >= 0"),
             number<DR>("max", &DR::max, "farthest kept depth, metres, > min")}));
        using SOR = StatisticalOutlierRemovalParams;
        r.push_back(entry<StatisticalOutlierRemoval>(
            "drop points whose mean distance to their k neighbours is unusually large",
            {number<SOR>("k", &SOR::k, "neighbours per point, >= 1"),
             number<SOR>("std_mul", &SOR::std_mul,
                         "threshold = mean + std_mul x stddev of the mean distances, >= 0")}));
        using ROR = RadiusOutlierRemovalParams;
        r.push_back(entry<RadiusOutlierRemoval>(
            "drop points with too few neighbours within a radius",
            {number<ROR>("radius", &ROR::radius, "neighbourhood radius, metres, > 0"),
             number<ROR>("min_neighbors", &ROR::min_neighbors,
                         "other points needed within radius, >= 1")}));
        using RP = RemovePlaneParams;
        r.push_back(entry<RemovePlane>(
            "remove the largest plane (RANSAC), e.g. the table; keeps it for later use",
            {number<RP>("distance", &RP::distance, "inlier distance to the plane, metres, > 0"),
             number<RP>("max_iterations", &RP::max_iterations, "RANSAC hypotheses, >= 1"),
             number<RP>("seed", &RP::seed, "seed of the hypothesis sampler"),
             number<RP>("min_inliers", &RP::min_inliers,
                        "smallest plane that counts as found, points, >= 3")}));
        using SC = SelectClusterParams;
        r.push_back(entry<SelectCluster>(
            "Euclidean clustering; keep the largest cluster or the one nearest a point",
            {number<SC>("tolerance", &SC::tolerance, "link distance, metres, > 0"),
             choice<SC, ClusterPick>("pick", &SC::pick, cluster_pick_from_name, cluster_pick_name,
                                     "largest | nearest"),
             point3<SC>("point", &SC::point, "world point for pick = nearest, metres"),
             number<SC>("min_size", &SC::min_size, "smallest cluster considered, >= 1")}));
        using VD = VoxelDownsampleParams;
        r.push_back(entry<VoxelDownsample>(
            "one point per occupied voxel (the centroid)",
            {number<VD>("leaf_size", &VD::leaf_size, "voxel edge, metres, > 0")}));
        using SA = SampleParams;
        r.push_back(
            entry<Sample>("exactly N points, uniformly at random or by farthest-point sampling",
                          {number<SA>("count", &SA::count, "points in the output, >= 1"),
                           choice<SA, SampleMethod>("method", &SA::method, sample_method_from_name,
                                                    sample_method_name, "random | farthest"),
                           number<SA>("seed", &SA::seed, "seed for method = random")}));
        using EN = EstimateNormalsParams;
        r.push_back(entry<EstimateNormals>(
            "PCA normals over the k nearest neighbours or a radius (not oriented)",
            {number<EN>("k", &EN::k, "neighbours per point, >= 3 (when radius = 0)"),
             number<EN>("radius", &EN::radius, "neighbourhood radius, metres; 0 = use k")}));
        using ON = OrientNormalsParams;
        r.push_back(entry<OrientNormals>(
            "turn the normals to point into the object: raycast | viewpoint | mesh",
            {text<ON>("method", &ON::method, "raycast | viewpoint | mesh"),
             number<ON>("rays", &ON::rays, "raycast: rays per side, odd, >= 1"),
             number<ON>("jitter_deg", &ON::jitter_deg, "raycast: ray jitter cone, degrees"),
             number<ON>("disc_radius_scale", &ON::disc_radius_scale,
                        "raycast: disc radius / local point spacing"),
             text<ON>("mesh", &ON::mesh, "mesh: path to the mesh (PLY/OBJ/STL)"),
             text<ON>("mesh_units", &ON::mesh_units, "mesh: m | mm"),
             number<ON>("seed", &ON::seed, "raycast: seed of the ray jitter")}));
        return r;
    }();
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
