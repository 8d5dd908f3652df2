// The pipeline config's typed YAML access (pipeline/yaml_access, pipeline/config): values of the
// wrong kind are InputErrors naming the full key and line; numbers written back (the resolved
// config, `fcgrasp stages`) are in their shortest form and read back to the same doubles.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <sstream>
#include <string>

#include "grasp/error.hpp"
#include "pipeline/config.hpp"
#include "pipeline/registry.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {
namespace {

/// The message of the InputError that parsing `yaml` throws, or "no error".
std::string config_error(const std::string& yaml, const std::vector<std::string>& sets = {}) {
    try {
        parse_pipeline_config(yaml, "/tmp", sets, "c.yaml");
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

TEST(ShortestNumber, WritesTheShortestFormThatReadsBack) {
    EXPECT_EQ(shortest_number(0.1), "0.1");
    EXPECT_EQ(shortest_number(0.004), "0.004");
    EXPECT_EQ(shortest_number(1e-6), "1e-06");
    EXPECT_EQ(shortest_number(3.0), "3");
    EXPECT_EQ(shortest_number(-2.5), "-2.5");
    EXPECT_EQ(shortest_number(1.0 / 0.0), ".inf");
    EXPECT_EQ(shortest_number(-1.0 / 0.0), "-.inf");
    EXPECT_EQ(shortest_number(0.0 / 0.0), ".nan");
}

TEST(ShortestNumber, ReadsBackBitForBitThroughYaml) {
    std::mt19937_64 rng(7);
    int checked = 0;
    for (int i = 0; i < 20000; ++i) {
        const std::uint64_t bits = rng();
        double value = 0.0;
        std::memcpy(&value, &bits, sizeof(value));
        if (!std::isfinite(value)) continue;
        const YAML::Node back = YAML::Load(shortest_number(value));
        ASSERT_EQ(back.as<double>(), value) << shortest_number(value);
        ++checked;
    }
    EXPECT_GT(checked, 19000);
    for (double value : {0.1, 0.004, 1e-6, 0.7, 1e300, 5e-324})
        EXPECT_EQ(YAML::Load(shortest_number(value)).as<double>(), value);
}

/// Every scalar of `written` equals the one at the same place in `read`; numbers as doubles.
void expect_same_numbers(const YAML::Node& written, const YAML::Node& read, const std::string& at) {
    ASSERT_EQ(written.Type(), read.Type()) << at;
    if (written.IsMap()) {
        for (const auto& kv : written) {
            const std::string key = kv.first.Scalar();
            ASSERT_TRUE(read[key]) << at << "." << key;
            expect_same_numbers(kv.second, read[key], at + "." + key);
        }
    } else if (written.IsSequence()) {
        ASSERT_EQ(written.size(), read.size()) << at;
        for (std::size_t i = 0; i < written.size(); ++i)
            expect_same_numbers(written[i], read[i], at + "[" + std::to_string(i) + "]");
    } else if (written.IsScalar()) {
        double number = 0.0;
        if (YAML::convert<double>::decode(written, number))
            EXPECT_EQ(read.as<double>(), number) << at;
        else
            EXPECT_EQ(read.Scalar(), written.Scalar()) << at;
    }
}

TEST(ResolvedConfig, TimeBudgetIsAutoByDefaultAndStreamTakesAutoTrueFalse) {
    const PipelineConfig c = parse_pipeline_config("source: {type: torus, count: 300}\n", "/tmp");
    EXPECT_TRUE(c.grasp.auto_time_budget);
    EXPECT_EQ(c.grasp.stream, PlanParams::Stream::kAuto);
    std::ostringstream text;
    text << c.resolved;
    const YAML::Node read = YAML::Load(text.str());
    EXPECT_EQ(read["grasp"]["time_budget_s"].as<std::string>(), "auto");
    EXPECT_EQ(read["grasp"]["stream"].as<std::string>(), "auto");
    const PipelineConfig fixed = parse_pipeline_config(
        "source: {type: torus, count: 300}\ngrasp: {time_budget_s: 3, stream: false}\n", "/tmp");
    EXPECT_FALSE(fixed.grasp.auto_time_budget);
    EXPECT_EQ(fixed.grasp.search.time_budget_s, 3.0);
    EXPECT_EQ(fixed.grasp.stream, PlanParams::Stream::kNever);
    EXPECT_THROW(parse_pipeline_config(
                     "source: {type: torus, count: 300}\ngrasp: {time_budget_s: soon}\n", "/tmp"),
                 InputError);
}

TEST(ResolvedConfig, MinOrientationConfidenceDefaultsToHalfAndIsChecked) {
    const PipelineConfig c = parse_pipeline_config("source: {type: torus, count: 300}\n", "/tmp");
    EXPECT_EQ(c.grasp.hand.min_orientation_confidence, 0.5);
    std::ostringstream text;
    text << c.resolved;
    EXPECT_EQ(YAML::Load(text.str())["grasp"]["min_orientation_confidence"].as<double>(), 0.5);
    const PipelineConfig off = parse_pipeline_config(
        "source: {type: torus, count: 300}\ngrasp: {min_orientation_confidence: 0}\n", "/tmp");
    EXPECT_EQ(off.grasp.hand.min_orientation_confidence, 0.0);
    try {
        parse_pipeline_config(
            "source: {type: torus, count: 300}\ngrasp: {min_orientation_confidence: 1.5}\n",
            "/tmp");
        ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("grasp.min_orientation_confidence"), std::string::npos) << what;
        EXPECT_NE(what.find("must be in [0, 1]"), std::string::npos) << what;
    }
}

TEST(ResolvedConfig, MinObservedContactsDefaultsToOneAndIsChecked) {
    const PipelineConfig c = parse_pipeline_config("source: {type: torus, count: 300}\n", "/tmp");
    EXPECT_EQ(c.grasp.hand.min_observed_contacts, 1);
    std::ostringstream text;
    text << c.resolved;
    EXPECT_EQ(YAML::Load(text.str())["grasp"]["min_observed_contacts"].as<int>(), 1);
    try {
        parse_pipeline_config(
            "source: {type: torus, count: 300}\ngrasp: {min_observed_contacts: 5}\n", "/tmp");
        ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("grasp.min_observed_contacts"), std::string::npos) << what;
        EXPECT_NE(what.find("must be in 0..4"), std::string::npos) << what;
    }
}

TEST(ResolvedConfig, InferredWeightDefaultsToPointEightAndIsChecked) {
    const PipelineConfig c = parse_pipeline_config("source: {type: torus, count: 300}\n", "/tmp");
    EXPECT_EQ(c.grasp.hand.inferred_weight, 0.8);
    std::ostringstream text;
    text << c.resolved;
    EXPECT_EQ(YAML::Load(text.str())["grasp"]["inferred_weight"].as<double>(), 0.8);
    for (const char* bad : {"0", "1.5", "-0.2"}) {
        try {
            parse_pipeline_config(std::string("source: {type: torus, count: 300}\ngrasp: "
                                              "{inferred_weight: ") +
                                      bad + "}\n",
                                  "/tmp");
            ADD_FAILURE() << "expected InputError for " << bad;
        } catch (const InputError& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("grasp.inferred_weight"), std::string::npos) << what;
            EXPECT_NE(what.find("must be in (0, 1]"), std::string::npos) << what;
        }
    }
}

TEST(ResolvedConfig, MaxSurfaceVariationDefaultsAndIsChecked) {
    const PipelineConfig c = parse_pipeline_config("source: {type: torus, count: 300}\n", "/tmp");
    EXPECT_EQ(c.grasp.hand.max_surface_variation, 0.04);
    std::ostringstream text;
    text << c.resolved;
    EXPECT_EQ(YAML::Load(text.str())["grasp"]["max_surface_variation"].as<double>(), 0.04);
    try {
        parse_pipeline_config(
            "source: {type: torus, count: 300}\ngrasp: {max_surface_variation: 0.5}\n", "/tmp");
        ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("grasp.max_surface_variation"), std::string::npos) << what;
        EXPECT_NE(what.find("must be in [0, 1/3]"), std::string::npos) << what;
    }
}

TEST(ResolvedConfig, WritesShortestNumbersThatReParseToTheSameValues) {
    const PipelineConfig c = parse_pipeline_config(
        "source: {type: torus, count: 300}\n"
        "stages:\n"
        "  - crop_box: {min: [-0.1, -0.2, -0.3], max: [0.1, 0.2, 0.3]}\n"
        "  - voxel_downsample: {leaf_size: 0.004}\n"
        "  - statistical_outlier_removal: {k: 8, std_mul: 1.1}\n"
        "grasp: {half_angle_deg: 10.3, time_budget_s: 0.7, max_span: 0.12}\n",
        "/tmp");
    // As the runner writes config.resolved.yaml.
    std::ostringstream text;
    text << c.resolved;
    const std::string yaml = text.str();
    EXPECT_EQ(yaml.find("00000000"), std::string::npos) << yaml;
    EXPECT_EQ(yaml.find("99999999"), std::string::npos) << yaml;
    EXPECT_NE(yaml.find("leaf_size: 0.004\n"), std::string::npos) << yaml;
    EXPECT_NE(yaml.find("min: [-0.1, -0.2, -0.3]"), std::string::npos) << yaml;
    EXPECT_NE(yaml.find("half_angle_deg: 10.3\n"), std::string::npos) << yaml;

    const YAML::Node read = YAML::Load(yaml);
    expect_same_numbers(c.resolved, read, "resolved");
    EXPECT_EQ(read["stages"][1]["voxel_downsample"]["leaf_size"].as<double>(), 0.004);
    EXPECT_EQ(read["stages"][0]["crop_box"]["max"][2].as<double>(), 0.3);
    EXPECT_EQ(read["stages"][2]["statistical_outlier_removal"]["std_mul"].as<double>(), 1.1);
    EXPECT_EQ(read["grasp"]["half_angle_deg"].as<double>(), 10.3);
    EXPECT_EQ(read["grasp"]["time_budget_s"].as<double>(), 0.7);
    EXPECT_EQ(read["grasp"]["max_span"].as<double>(), 0.12);

    // Read back as a config, the resolved file builds the same pipeline.
    const PipelineConfig again = parse_pipeline_config(yaml, "/tmp");
    std::ostringstream text_again;
    text_again << again.resolved;
    EXPECT_EQ(text_again.str(), yaml);
}

TEST(StageDocs, DefaultsAreShortestNumbers) {
    bool saw_leaf_size = false;
    for (const StageDoc& stage : stage_docs()) {
        for (const ParamDoc& param : stage.params) {
            EXPECT_EQ(param.default_value.find("00000000"), std::string::npos)
                << stage.name << "." << param.name << " = " << param.default_value;
            EXPECT_EQ(param.default_value.find("99999999"), std::string::npos)
                << stage.name << "." << param.name << " = " << param.default_value;
            if (stage.name == "voxel_downsample" && param.name == "leaf_size") {
                EXPECT_EQ(param.default_value, "0.004");
                saw_leaf_size = true;
            }
        }
    }
    EXPECT_TRUE(saw_leaf_size);
}

TEST(YamlAccess, NamesTheKeyTheKindAndTheLine) {
    const YAML::Node root = YAML::Load("a: 1\nb:\n  c: [x]\n  d: {e: 1}\n  f: abc\n");
    try {
        yaml_path(root["b"]["c"], "b.c");
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "line 3: b.c: expected a path (string), got a list");
    }
    try {
        yaml_scalar<int>(root["b"]["f"], "b.f", "an integer");
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "line 5: b.f: expected an integer, got 'abc'");
    }
    const YAML::Node& b = root["b"];
    EXPECT_THROW(yaml_scalar<double>(b["missing"], "b.missing", "a number"), InputError);
    EXPECT_EQ(yaml_shown(b["d"]), "a map");
    EXPECT_EQ(yaml_line(root["b"]["d"]), 4);
    // A copy (YAML::Clone) and a --set value do not know their lines.
    EXPECT_EQ(yaml_line(YAML::Clone(root["b"])["d"]), 0);
    EXPECT_EQ(yaml_line(YAML::Load("[1]")), 0);
    EXPECT_EQ(yaml_line(YAML::Node(2.0)), 0);
}

TEST(ConfigErrors, ValuesOfTheWrongKindNameTheFullKey) {
    const std::string intrinsics = "  intrinsics: {fx: 525, fy: 525, cx: 1.5, cy: 1}\n";
    EXPECT_EQ(config_error("source:\n  type: depth\n  depth: [a.png]\n" + intrinsics),
              "c.yaml: line 3: source.depth: expected a path (string), got a list");
    EXPECT_EQ(config_error("source:\n  type: depth\n" + intrinsics +
                           "  frames:\n    - {depth: a.png, pose: [0, 0, 0, 0, 0, 0, 1]}\n"
                           "    - {depth: b.png, mask: [1], pose: [0, 0, 0, 0, 0, 0, 1]}\n"),
              "c.yaml: line 6: source.frames[1].mask: expected a path (string), got a list");
    EXPECT_EQ(config_error("source:\n  type: depth\n  trajectory: {a: 1}\n" + intrinsics),
              "c.yaml: line 3: source.trajectory: expected a path (string), got a map");
    EXPECT_EQ(config_error("source:\n  type: pcd\n  normals: [inward]\n  path: a.pcd\n"),
              "c.yaml: line 3: source.normals: expected inward or unoriented, got a list");
    EXPECT_EQ(config_error("source: {type: mesh, path: {file: a.ply}}\n"),
              "c.yaml: line 1: source.path: expected a path (string), got a map");
    EXPECT_EQ(config_error("source: {type: torus}\noutput: {dir: out, ? [x] : 1}\n"),
              "c.yaml: line 2: output: expected a key name (string), got a list");
    EXPECT_EQ(config_error("source: {type: torus}\nstages: [ {crop_box: {min: [0, 0]}} ]\n"),
              "c.yaml: line 2: crop_box.min: expected [x, y, z], got a list of 2");
    // --set values have no line in the config.
    EXPECT_EQ(config_error("source: {type: torus}\n", {"source.count=[1]"}),
              "c.yaml: source.count: expected an integer, got a list");
    EXPECT_EQ(config_error("source: {type: torus}\n", {"source.type.x=1"}),
              "c.yaml: --set source.type.x: source.type is 'torus', not a map");
}

TEST(Contracts, AreCheckedWhenThePipelineIsBuiltFromTheParameters) {
    // viewpoint orientation needs sensors: a torus (no sensor) is refused before any data is read,
    // a depth image (a camera) is not; raycast needs none.
    const std::string torus = "source: {type: torus, count: 200}\n";
    EXPECT_EQ(config_error(torus + "stages:\n  - orient_normals: {method: viewpoint}\n"),
              "c.yaml: stages[0] orient_normals: needs sensor positions (a depth image, a pose or "
              "a PCD VIEWPOINT), which neither the source nor an earlier stage makes");
    EXPECT_EQ(config_error(torus + "stages:\n  - orient_normals: {method: raycast}\n"), "no error");
    // Normals come from estimate_normals: a scan without them cannot be oriented first.
    EXPECT_NE(config_error("source: {type: depth, depth: d.png, intrinsics: {fx: 1, fy: 1, cx: 0, "
                           "cy: 0}}\nstages:\n  - orient_normals: {method: viewpoint}\n")
                  .find("stages[0] orient_normals: needs normals"),
              std::string::npos);
    EXPECT_EQ(config_error("source: {type: depth, depth: d.png, intrinsics: {fx: 1, fy: 1, cx: 0, "
                           "cy: 0}}\nstages:\n  - estimate_normals: {k: 10}\n"
                           "  - orient_normals: {method: viewpoint}\n"),
              "no error");
    // depth_range measures from the sensor.
    EXPECT_NE(config_error(torus + "stages:\n  - depth_range: {min: 0.1, max: 1}\n")
                  .find("stages[0] depth_range: needs sensor positions"),
              std::string::npos);
    // A mesh for orientation is loaded when the stage is built.
    EXPECT_NE(config_error(torus + "stages:\n  - orient_normals: {method: mesh, mesh: none.ply}\n")
                  .find("none.ply"),
              std::string::npos);
}

TEST(Contracts, ContextItemsMustBeAddedBeforeTheyAreRead) {
    std::uint32_t fields = kFieldNormals, context = 0;
    StageContract reads_plane;
    reads_plane.reads = kContextSupportPlane;
    try {
        check_contract(reads_plane, "stages[0] uses_table", fields, context);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "stages[0] uses_table: reads a removed support plane (remove_plane), which "
                  "neither the source nor an earlier stage adds");
    }
    StageContract adds_plane;
    adds_plane.adds = kContextSupportPlane;
    adds_plane.makes = kFieldInwardNormals;
    check_contract(adds_plane, "stages[0] remove_plane", fields, context);
    EXPECT_EQ(context, static_cast<std::uint32_t>(kContextSupportPlane));
    EXPECT_EQ(fields, static_cast<std::uint32_t>(kFieldNormals | kFieldInwardNormals));
    EXPECT_NO_THROW(check_contract(reads_plane, "stages[1] uses_table", fields, context));
    // Removed fields are gone for later stages.
    StageContract removes;
    removes.removes = kFieldInwardNormals;
    check_contract(removes, "stages[2] estimate_normals", fields, context);
    EXPECT_EQ(fields, static_cast<std::uint32_t>(kFieldNormals));
}

}  // namespace
}  // namespace fcgrasp
