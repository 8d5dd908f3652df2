#pragma once
/// `fcgrasp batch`: the manifest of a dataset (its items), their stable output names and their
/// shards.
#include <cstddef>
#include <string>
#include <vector>

#include "pipeline/default_config.hpp"

namespace fcgrasp {

/// One item of a manifest: what one `fcgrasp run` of the batch runs.
struct BatchItem {
    /// The stable key of the item (its name's hash and its shard): the path as the manifest gives
    /// it (a glob's match), relative to the manifest's folder, followed by the item's options as
    /// written (" grasp.depth=3"); or the manifest's explicit `id`.
    std::string id;
    std::string input;                   ///< the config, scan, mesh or depth image; absolute
    std::vector<std::string> overrides;  ///< the item's own KEY=VALUE overrides, in order
    /// A data file's default pipeline: intrinsics (absolute), units, count and depth scale.
    DefaultPipelineOptions defaults;
    std::string name;       ///< its output folder inside the batch's folder; unique
    std::size_t index = 0;  ///< position in the manifest (0-based): the order of the summaries
    std::string where;      ///< "MANIFEST:LINE", for messages
};

struct BatchManifest {
    std::string path;  ///< the manifest file
    std::vector<BatchItem> items;
};

/// Reads a manifest; its format from the extension: .yaml/.yml (a list of items, or a map with
/// `items:`), .csv (a header row with `path` and optional `id`, `intrinsics`, `depth_scale`,
/// `units`, `count` and KEY columns like grasp.half_angle_deg), anything else plain text (one
/// item a line: PATH [OPTION=VALUE ...], `#` comments). PATH is a config (.yaml), a scan, mesh or
/// depth image, or a glob (*, ?, [...]) over them; relative paths resolve against the manifest's
/// folder. Throws InputError("MANIFEST:LINE", ...) for anything wrong: an unknown option, a
/// glob matching nothing, two items with one id, no items. Item files are not opened: a missing
/// one is that item's failure, not the manifest's.
BatchManifest load_batch_manifest(const std::string& path);

/// The same from text; `format` is "text", "yaml" or "csv"; relative paths resolve against
/// `base_dir` and messages name `path`.
BatchManifest parse_batch_manifest(const std::string& text, const std::string& format,
                                   const std::string& path, const std::string& base_dir);

/// The output folder names of items with these ids and paths: the path's stem (characters other
/// than letters, digits, '.', '_' and '-' become '_'); stems shared by several items (two
/// milk.pcd in different folders, one file with two sets of overrides) get "-" and the first 8
/// hex digits of the SHA-256 of their id, so every name depends only on the manifest's items.
std::vector<std::string> batch_item_names(const std::vector<std::string>& ids,
                                          const std::vector<std::string>& paths);

/// Shard I of N (I from 0 to N-1).
struct BatchShard {
    std::size_t index = 0;
    std::size_t count = 1;
};

/// "I/N" → shard; throws InputError("--shard", ...) unless 0 <= I < N.
BatchShard parse_batch_shard(const std::string& text);

/// The shard of an item: the first 64 bits of the SHA-256 of its id modulo `count`, so the same
/// on every machine and unchanged when other items are added or removed.
std::size_t batch_shard_of(const std::string& item_id, std::size_t count);

/// The manifest's items in `shard`, in manifest order.
std::vector<BatchItem> batch_shard_items(const BatchManifest& manifest, BatchShard shard);

/// What the item runs: its file and options with `batch_overrides` (`fcgrasp batch --set`)
/// first and the item's own after them, so the item's win, and both win over the config.
RunInput batch_run_input(const BatchItem& item, const std::vector<std::string>& batch_overrides);

}  // namespace fcgrasp
