// The batch manifest: its three formats, globs, options and overrides, the rejection of bad
// manifests (one line naming the file and line), stable names, the shards, and the summaries'
// merge.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "grasp/error.hpp"
#include "pipeline/batch_manifest.hpp"
#include "pipeline/batch_summary.hpp"
#include "pipeline/default_config.hpp"
#include "pipeline/provenance.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class BatchManifestTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_manifest_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "a");
        fs::create_directories(dir_ / "b");
        for (const char* f : {"a/milk.pcd", "b/milk.pcd", "a/duck.ply", "a/cup.png"})
            std::ofstream(dir_ / f) << "x";
        std::ofstream(dir_ / "torus.yaml")
            << "source: { type: torus, count: 300, seed: 1 }\ngrasp: { depth: 4 }\n";
    }
    void TearDown() override { fs::remove_all(dir_); }

    BatchManifest parse(const std::string& text, const std::string& format) const {
        return parse_batch_manifest(text, format, "m", dir_.string());
    }
    /// The InputError message of parsing `text`, "" when it parses.
    std::string error_of(const std::string& text, const std::string& format) const {
        try {
            parse(text, format);
        } catch (const InputError& e) {
            return e.what();
        }
        return "";
    }
    std::string abs(const std::string& rel) const { return (dir_ / rel).lexically_normal(); }

    fs::path dir_;
};

TEST_F(BatchManifestTest, TextLinesWithOptionsAndComments) {
    const BatchManifest m = parse(
        "# a comment\n\na/milk.pcd count=300 grasp.depth=3\n  torus.yaml # trailing\n"
        "a/cup.png intrinsics=cam.json depth_scale=5000 units=mm\n",
        "text");
    ASSERT_EQ(m.items.size(), 3u);
    EXPECT_EQ(m.items[0].input, abs("a/milk.pcd"));
    EXPECT_EQ(m.items[0].id, "a/milk.pcd count=300 grasp.depth=3");
    EXPECT_EQ(m.items[0].defaults.count, 300);
    EXPECT_EQ(m.items[0].overrides, std::vector<std::string>{"grasp.depth=3"});
    EXPECT_EQ(m.items[0].where, "m:3");
    EXPECT_EQ(m.items[1].input, abs("torus.yaml"));
    EXPECT_EQ(m.items[1].id, "torus.yaml");
    EXPECT_EQ(m.items[1].index, 1u);
    EXPECT_EQ(m.items[2].defaults.intrinsics, abs("cam.json"));
    EXPECT_EQ(m.items[2].defaults.depth_units_per_m, 5000);
    EXPECT_EQ(m.items[2].defaults.units, "mm");
}

TEST_F(BatchManifestTest, ObjectsNamedAsOnTheCommandLine) {
    const BatchManifest m =
        parse("a/cup.png intrinsics=cam.json pick_pixel=365,322 max_objects=2\n", "text");
    ASSERT_EQ(m.items.size(), 1u);
    EXPECT_EQ(m.items[0].overrides,
              (std::vector<std::string>{"stages.segment_objects.pick=pixel",
                                        "stages.segment_objects.pixel=[365, 322]",
                                        "stages.segment_objects.max_objects=2"}));
}

TEST_F(BatchManifestTest, YamlListOrItemsMapWithSet) {
    const std::string list =
        "- torus.yaml\n- path: a/milk.pcd\n  count: 300\n  set: {grasp.depth: 3, "
        "grasp.half_angle_deg: 15}\n- {path: a/duck.ply, id: the-duck}\n";
    for (const std::string& text : {list, "items:\n" + list}) {
        const BatchManifest m = parse(text, "yaml");
        ASSERT_EQ(m.items.size(), 3u);
        EXPECT_EQ(m.items[0].id, "torus.yaml");
        EXPECT_EQ(m.items[1].overrides,
                  (std::vector<std::string>{"grasp.depth=3", "grasp.half_angle_deg=15"}));
        EXPECT_EQ(m.items[1].defaults.count, 300);
        EXPECT_EQ(m.items[2].id, "the-duck");
        EXPECT_EQ(m.items[2].name, "duck");
    }
}

TEST_F(BatchManifestTest, CsvHeaderColumnsAndQuotes) {
    const BatchManifest m = parse(
        "path,count,grasp.depth,id\n\"a/milk.pcd\",300,3,\n torus.yaml ,,,\"my, torus\"\n", "csv");
    ASSERT_EQ(m.items.size(), 2u);
    EXPECT_EQ(m.items[0].id, "a/milk.pcd count=300 grasp.depth=3");
    EXPECT_EQ(m.items[0].overrides, std::vector<std::string>{"grasp.depth=3"});
    EXPECT_EQ(m.items[1].id, "my, torus");
    EXPECT_TRUE(m.items[1].overrides.empty());
    EXPECT_EQ(m.items[1].where, "m:3");
}

TEST_F(BatchManifestTest, GlobsExpandSortedRelativeToTheManifest) {
    const BatchManifest m = parse("*/milk.pcd grasp.depth=3\na/*.p[ln]*\n", "text");
    ASSERT_EQ(m.items.size(), 4u);
    EXPECT_EQ(m.items[0].id, "a/milk.pcd grasp.depth=3");
    EXPECT_EQ(m.items[1].id, "b/milk.pcd grasp.depth=3");
    EXPECT_EQ(m.items[1].overrides, std::vector<std::string>{"grasp.depth=3"});
    EXPECT_EQ(m.items[2].id, "a/cup.png");
    EXPECT_EQ(m.items[3].id, "a/duck.ply");
}

TEST_F(BatchManifestTest, LoadPicksTheFormatFromTheExtension) {
    std::ofstream(dir_ / "m.csv") << "path\ntorus.yaml\n";
    std::ofstream(dir_ / "m.yaml") << "- torus.yaml\n";
    std::ofstream(dir_ / "m.txt") << "torus.yaml\n";
    for (const char* f : {"m.csv", "m.yaml", "m.txt"}) {
        const BatchManifest m = load_batch_manifest((dir_ / f).string());
        ASSERT_EQ(m.items.size(), 1u) << f;
        EXPECT_EQ(m.items[0].input, abs("torus.yaml")) << f;
    }
}

TEST_F(BatchManifestTest, TheSampleManifestsListTheSameItemsInEachFormat) {
    const std::string dir = std::string(FCGRASP_SOURCE_DIR) + "/samples/batch/";
    const BatchManifest yaml = load_batch_manifest(dir + "samples.yaml");
    ASSERT_EQ(yaml.items.size(), 7u);  // the glob matches two scans
    for (const char* f : {"samples.txt", "samples.csv"}) {
        const BatchManifest m = load_batch_manifest(dir + f);
        ASSERT_EQ(m.items.size(), yaml.items.size()) << f;
        for (std::size_t i = 0; i < m.items.size(); ++i) {
            EXPECT_EQ(m.items[i].id, yaml.items[i].id) << f;
            EXPECT_EQ(m.items[i].name, yaml.items[i].name) << f;
            EXPECT_EQ(m.items[i].input, yaml.items[i].input) << f;
            EXPECT_EQ(m.items[i].overrides, yaml.items[i].overrides) << f;
            EXPECT_EQ(m.items[i].defaults.intrinsics, yaml.items[i].defaults.intrinsics) << f;
        }
    }
    for (const BatchItem& it : yaml.items) EXPECT_TRUE(fs::exists(it.input)) << it.input;
    EXPECT_EQ(yaml.items[2].name.rfind("milk-", 0), 0u);
    EXPECT_NE(yaml.items[2].name, yaml.items[3].name);
}

TEST_F(BatchManifestTest, BadManifestsNameTheFileAndLine) {
    EXPECT_EQ(error_of("torus.yaml\nnothing/*.pcd\n", "text"),
              "m:2: the glob 'nothing/*.pcd' matches no file (relative to " + dir_.string() + ")");
    EXPECT_EQ(error_of("a/milk.pcd colour=red\n", "text"),
              "m:1: unknown option 'colour'; an item takes id, intrinsics, depth_scale, units, "
              "count, pick_pixel, pick_point, object_mask, max_objects, or a KEY override like "
              "grasp.half_angle_deg");
    EXPECT_EQ(error_of("a/milk.pcd depth\n", "text"),
              "m:1: 'depth' is not OPTION=VALUE; an item takes id, intrinsics, depth_scale, "
              "units, count, pick_pixel, pick_point, object_mask, max_objects, or a KEY "
              "override like grasp.half_angle_deg");
    // The objects named, as fcgrasp run's options: they become segment_objects' keys.
    EXPECT_EQ(error_of("a/milk.pcd pick_pixel=3\n", "text"),
              "m:1: pick_pixel: '3' must be U,V (column, row), e.g. 365,322");
    EXPECT_EQ(error_of("a/milk.pcd max_objects=0\n", "text"),
              "m:1: max_objects: = '0' must be an integer >= 1");
    EXPECT_EQ(error_of("a/milk.pcd count=2\n", "text"),
              "m:1: count: = '2' must be an integer >= 4");
    EXPECT_EQ(error_of("a/milk.pcd units=cm\n", "text"), "m:1: units: = 'cm' must be m or mm");
    EXPECT_EQ(error_of("torus.yaml\n\ntorus.yaml\n", "text"),
              "m:3: the item 'torus.yaml' is already listed at line 1; drop one, or give one an "
              "id");
    EXPECT_EQ(error_of("torus.yaml count=300\n", "text"),
              "m:1: intrinsics, depth_scale, units and count apply to a scan, mesh or depth "
              "image, not to the config 'torus.yaml'; set them in its source");
    EXPECT_EQ(error_of("# nothing\n", "text"), "m: lists no items");
    EXPECT_EQ(error_of("count\n300\n", "csv"),
              "m:1: the header row has no 'path' column; columns: path, id, intrinsics, "
              "depth_scale, units, count, or KEY overrides");
    EXPECT_EQ(error_of("path,count\ntorus.yaml\n", "csv"), "m:2: has 1 fields and the header 2");
    EXPECT_EQ(error_of("path\n\"torus.yaml\n", "csv"),
              "m:2: a quoted field is not closed on its line");
    EXPECT_EQ(error_of("- torus.yaml\n- [1, 2]\n", "yaml"),
              "m:2: an item is a path or a map with path:");
    EXPECT_EQ(error_of("source: {type: torus}\n", "yaml"),
              "m:1: unknown key 'source'; a YAML manifest is a list of items or a map with items:");
    EXPECT_EQ(error_of("- torus.yaml\n- {path: a/milk.pcd, set: 3}\n", "yaml"),
              "m:2: set: is a map of KEY: VALUE like {grasp.depth: 3}");
}

TEST_F(BatchManifestTest, OverridesPrecedenceItemOverBatchOverConfig) {
    const BatchManifest m = parse("torus.yaml grasp.depth=2\ntorus.yaml id=plain\n", "text");
    const std::vector<std::string> batch = {"grasp.depth=3", "grasp.half_angle_deg=12"};
    const PipelineConfig item = run_input_config(batch_run_input(m.items[0], batch));
    EXPECT_EQ(item.grasp.search.depth, 2);                   // the item's own
    EXPECT_DOUBLE_EQ(item.grasp.search.half_angle_deg, 12);  // the batch's --set
    const PipelineConfig plain = run_input_config(batch_run_input(m.items[1], batch));
    EXPECT_EQ(plain.grasp.search.depth, 3);  // the batch's over the config's 4
    const PipelineConfig none = run_input_config(batch_run_input(m.items[1], {}));
    EXPECT_EQ(none.grasp.search.depth, 4);  // the config's
}

TEST_F(BatchManifestTest, NamesAreStemsAndCollisionsGetTheIdsHash) {
    const BatchManifest m = parse("a/milk.pcd\nb/milk.pcd\na/duck.ply\n", "text");
    ASSERT_EQ(m.items.size(), 3u);
    EXPECT_EQ(m.items[0].name, "milk-" + sha256_text("a/milk.pcd").substr(0, 8));
    EXPECT_EQ(m.items[1].name, "milk-" + sha256_text("b/milk.pcd").substr(0, 8));
    EXPECT_NE(m.items[0].name, m.items[1].name);
    EXPECT_EQ(m.items[2].name, "duck");
    // The same in another order: a name depends on the items, not on their order.
    const BatchManifest r = parse("a/duck.ply\nb/milk.pcd\na/milk.pcd\n", "text");
    EXPECT_EQ(r.items[2].name, m.items[0].name);
    EXPECT_EQ(r.items[1].name, m.items[1].name);
    // Odd characters and a leading dot cannot escape the folder or hide it.
    EXPECT_EQ(batch_item_names({"x"}, {"/d/.hidden scan!.pcd"})[0], "_.hidden_scan_");
}

TEST_F(BatchManifestTest, ShardsCoverEveryItemOnceAndStayWhenAnItemIsAdded) {
    std::string text;
    for (int k = 0; k < 40; ++k) text += "torus.yaml id=item" + std::to_string(k) + "\n";
    const BatchManifest m = parse(text, "text");
    const BatchManifest more = parse(text + "torus.yaml id=new\n", "text");
    for (std::size_t n = 1; n <= 5; ++n) {
        std::multiset<std::string> seen;
        for (std::size_t i = 0; i < n; ++i) {
            const std::vector<BatchItem> shard = batch_shard_items(m, {i, n});
            for (const BatchItem& it : shard) seen.insert(it.id);
            // Adding an item moves no other item to another shard.
            std::vector<std::string> before, after;
            for (const BatchItem& it : shard) before.push_back(it.id);
            for (const BatchItem& it : batch_shard_items(more, {i, n}))
                if (it.id != "new") after.push_back(it.id);
            EXPECT_EQ(before, after) << i << "/" << n;
            if (n > 1) {
                EXPECT_LT(shard.size(), m.items.size()) << i << "/" << n;
            }
        }
        EXPECT_EQ(seen.size(), m.items.size()) << n;
        for (const BatchItem& it : m.items) EXPECT_EQ(seen.count(it.id), 1u) << it.id;
    }
    EXPECT_EQ(parse_batch_shard("2/5").index, 2u);
    EXPECT_EQ(parse_batch_shard("2/5").count, 5u);
    for (const char* bad : {"5/5", "1", "-1/3", "a/b", "0/0"}) {
        try {
            parse_batch_shard(bad);
            ADD_FAILURE() << bad;
        } catch (const InputError& e) {
            EXPECT_EQ(e.what(), "--shard: '" + std::string(bad) +
                                    "' must be I/N with N >= 1 and I from 0 to N-1, e.g. 0/4");
        }
    }
}

TEST_F(BatchManifestTest, MergeFoldsShardsInManifestOrderAndNamesMissingOnes) {
    const auto record = [](std::size_t index, const std::string& status) {
        BatchRecord r;
        r.index = index;
        r.item = r.name = "item" + std::to_string(index);
        r.status = status;
        r.exit_code = status == "complete" ? 0 : 2;
        r.best_epsilon = 0.1 * static_cast<double>(index);
        r.reason = status == "complete" ? "" : "x.pcd: no such file, \"quoted\"";
        return r;
    };
    write_batch_summary(dir_.string(), batch_summary_stem(BatchShard{1, 3}),
                        {record(0, "complete"), record(3, "failed")}, "m", BatchShard{1, 3});
    write_batch_summary(dir_.string(), batch_summary_stem(BatchShard{0, 3}),
                        {record(1, "complete"), record(2, "complete")}, "m", BatchShard{0, 3});
    BatchMerge merge = merge_batch_summaries(dir_.string());
    EXPECT_EQ(merge.shards, 3u);
    EXPECT_EQ(merge.missing, std::vector<std::size_t>{2});
    EXPECT_FALSE(merge.all_complete());
    const std::vector<BatchRecord> merged = read_batch_summary((dir_ / "summary.json").string());
    ASSERT_EQ(merged.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(merged[i].index, i);
    EXPECT_EQ(merged[3].reason, "x.pcd: no such file, \"quoted\"");
    EXPECT_DOUBLE_EQ(*merged[2].best_epsilon, 0.2);
    const std::string csv = batch_summary_csv(merged);
    EXPECT_NE(csv.find("\"x.pcd: no such file, \"\"quoted\"\"\""), std::string::npos) << csv;
    // A second sharding in the folder needs --shards to pick one.
    write_batch_summary(dir_.string(), batch_summary_stem(BatchShard{0, 1}),
                        {record(0, "complete")}, "m", BatchShard{0, 1});
    EXPECT_THROW(merge_batch_summaries(dir_.string()), InputError);
    merge = merge_batch_summaries(dir_.string(), 1);
    EXPECT_TRUE(merge.all_complete());
}

// ---------------------------------------------------------------------------------------------
// object_choice_overrides (pipeline/default_config.hpp): fcgrasp run's --pick-pixel,
// --pick-point, --object-mask and --max-objects as segment_objects' keys.

std::string choice_error(const ObjectChoice& choice) {
    try {
        object_choice_overrides(choice);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(ObjectChoiceOverrides, APixelOrAPointBecomesThePick) {
    EXPECT_TRUE(object_choice_overrides(ObjectChoice{}).empty());
    ObjectChoice pixel;
    pixel.pick_pixel = "365,322";
    EXPECT_EQ(object_choice_overrides(pixel),
              (std::vector<std::string>{"stages.segment_objects.pick=pixel",
                                        "stages.segment_objects.pixel=[365, 322]"}));
    pixel.pick_pixel = "0,0";
    EXPECT_EQ(object_choice_overrides(pixel)[1], "stages.segment_objects.pixel=[0, 0]");
    ObjectChoice point;
    point.pick_point = "0.5,-0.25,1";
    EXPECT_EQ(object_choice_overrides(point),
              (std::vector<std::string>{"stages.segment_objects.pick=point",
                                        "stages.segment_objects.point=[0.5, -0.25, 1]"}));
    ObjectChoice most;
    most.max_objects = 3;
    EXPECT_EQ(object_choice_overrides(most),
              (std::vector<std::string>{"stages.segment_objects.max_objects=3"}));
    most.max_objects.reset();  // segment_objects' default
    EXPECT_TRUE(object_choice_overrides(most).empty());
}

TEST(ObjectChoiceOverrides, RejectsMalformedValuesNamingTheOption) {
    ObjectChoice c;
    for (const char* text : {"a,b", "1,2,3", "365", "1,,2", ",5"}) {
        c.pick_pixel = text;
        EXPECT_EQ(choice_error(c), std::string("--pick-pixel: '") + text +
                                       "' must be U,V (column, row), e.g. 365,322");
    }
    for (const char* text : {"-1,5", "1.5,2", "3,-0.5"}) {
        c.pick_pixel = text;
        EXPECT_EQ(choice_error(c), std::string("--pick-pixel: '") + text +
                                       "' must be whole pixels U,V >= 0 (column, row)");
    }
    c.pick_pixel = "365,322";
    c.pick_point = "0.1,0.2,0.9";
    EXPECT_EQ(choice_error(c), "--pick-pixel: give --pick-pixel or --pick-point, not both");
    c.pick_pixel.clear();
    c.pick_point = "0.1,0.2";
    EXPECT_EQ(choice_error(c),
              "--pick-point: '0.1,0.2' must be X,Y,Z in metres, e.g. 0.07,0.14,0.99");
    c.pick_point = "0.1,nan,0.9";
    EXPECT_EQ(choice_error(c),
              "--pick-point: '0.1,nan,0.9' must be X,Y,Z in metres, e.g. 0.07,0.14,0.99");
    c.pick_point.clear();
    c.max_objects = -1;
    EXPECT_EQ(choice_error(c), "--max-objects: = -1 must be >= 1");
    c.max_objects = 0;
    EXPECT_EQ(choice_error(c), "--max-objects: = 0 must be >= 1");
}

TEST(ObjectChoiceOverrides, AMaskFileBecomesTheSourcesObjectMask) {
    const fs::path dir =
        fs::path(::testing::TempDir()) / ("fcgrasp_object_choice_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string mask = (dir / "mask.png").string();
    std::ofstream(mask) << "x";
    ObjectChoice c;
    c.object_mask = (dir / "." / "mask.png").string();
    c.max_objects = 2;
    EXPECT_EQ(object_choice_overrides(c),
              (std::vector<std::string>{"source.object_mask=\"" + mask + "\"",
                                        "stages.segment_objects.max_objects=2"}));
    c.object_mask = (dir / "missing.png").string();
    EXPECT_EQ(choice_error(c), c.object_mask + ": no such file (--object-mask)");
    fs::remove_all(dir);
}

}  // namespace
}  // namespace fcgrasp
