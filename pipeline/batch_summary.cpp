#include "pipeline/batch_summary.hpp"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "grasp/error.hpp"
#include "io/atomic_file.hpp"
#include "io/grasp_json.hpp"
#include "pipeline/provenance.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The provenance block without the output folder, which the batch chooses per item.
json without_output_dir(json p) {
    if (p.is_object() && p.contains("resolved_config") && p["resolved_config"].is_object() &&
        p["resolved_config"].contains("output") && p["resolved_config"]["output"].is_object())
        p["resolved_config"]["output"].erase("dir");
    return p;
}

json field(const json& doc, const char* key) {
    return doc.is_object() && doc.contains(key) ? doc[key] : json();
}

/// The first input whose path or hash differs, for the reason line.
std::string changed_input(const json& stored, const json& now) {
    for (const json& n : now.is_array() ? now : json::array()) {
        bool same = false;
        for (const json& s : stored.is_array() ? stored : json::array()) same = same || s == n;
        if (!same) return field(n, "path").is_string() ? field(n, "path").get<std::string>() : "";
    }
    return "one is no longer read";
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) {
        if (c == '"') q += '"';
        q += c == '\n' || c == '\r' ? ' ' : c;
    }
    return q + "\"";
}

std::string number_text(double v) {
    std::ostringstream s;
    s << std::setprecision(9) << v;
    return s.str();
}

json record_json(const BatchRecord& r) {
    return {{"index", r.index},
            {"item", r.item},
            {"name", r.name},
            {"status", r.status},
            {"ran", r.ran},
            {"exit_code", r.exit_code ? json(*r.exit_code) : json()},
            {"points", r.points},
            {"grasps_found", r.grasps_found},
            {"grasps_written", r.grasps_written},
            {"best_epsilon", r.best_epsilon ? json(*r.best_epsilon) : json()},
            {"reason", r.reason},
            {"seconds", r.seconds},
            {"wall_seconds", r.wall_seconds},
            {"run_id", r.run_id}};
}

BatchRecord record_from_json(const json& j, const std::string& path) {
    try {
        BatchRecord r;
        r.index = j.at("index").get<std::size_t>();
        r.item = j.at("item").get<std::string>();
        r.name = j.at("name").get<std::string>();
        r.status = j.at("status").get<std::string>();
        r.ran = j.at("ran").get<bool>();
        if (!j.at("exit_code").is_null()) r.exit_code = j["exit_code"].get<int>();
        r.points = j.at("points").get<std::uint64_t>();
        r.grasps_found = j.at("grasps_found").get<std::uint64_t>();
        r.grasps_written = j.at("grasps_written").get<std::uint64_t>();
        if (!j.at("best_epsilon").is_null()) r.best_epsilon = j["best_epsilon"].get<double>();
        r.reason = j.at("reason").get<std::string>();
        r.seconds = j.at("seconds").get<double>();
        r.wall_seconds = j.at("wall_seconds").get<double>();
        r.run_id = j.at("run_id").get<std::string>();
        return r;
    } catch (const json::exception& e) {
        throw InputError(path, std::string("an item of the summary is malformed: ") + e.what());
    }
}

}  // namespace

std::string why_not_complete(const std::string& folder, const PipelineConfig& config) {
    const fs::path dir(folder);
    for (const char* f : {"grasps.json", "stages.json", "points.pcd", "config.resolved.yaml"})
        if (!fs::exists(dir / f)) return std::string("no ") + f;
    json grasps, stages, now;
    try {
        grasps = read_json((dir / "grasps.json").string());
        stages = read_json((dir / "stages.json").string());
        now = without_output_dir(provenance(config));
    } catch (const std::exception& e) {
        return e.what();
    }
    const json run_id = field(grasps, "run_id");
    if (!run_id.is_string() || run_id != field(stages, "run_id"))
        return "grasps.json and stages.json are not of one run";
    const json stored = without_output_dir(field(grasps, "provenance"));
    if (!stored.is_object()) return "grasps.json has no provenance";
    if (field(stored, "version") != now["version"])
        return "written by fcgrasp " + field(stored, "version").dump() + ", this is " +
               now["version"].get<std::string>();
    if (field(stored, "config") != field(now, "config")) return "the config file changed";
    if (field(stored, "inputs") != now["inputs"])
        return "an input file changed: " + changed_input(field(stored, "inputs"), now["inputs"]);
    if (field(stored, "resolved_config") != now["resolved_config"])
        return "the resolved config changed (an override, or a default)";
    return "";
}

void read_batch_result(const std::string& folder, BatchRecord& record) {
    const fs::path dir(folder);
    const json grasps = read_json((dir / "grasps.json").string());
    const json stages = read_json((dir / "stages.json").string());
    try {
        record.points = grasps.at("stats").at("num_points").get<std::uint64_t>();
        record.grasps_found = grasps.at("stats").at("num_grasps").get<std::uint64_t>();
        record.grasps_written = grasps.at("grasps").size();
        record.best_epsilon.reset();
        for (const json& g : grasps["grasps"]) {
            const double e = g.at("epsilon").get<double>();
            if (!record.best_epsilon || e > *record.best_epsilon) record.best_epsilon = e;
        }
        record.reason = grasps.value("reason", "");
        record.run_id = grasps.at("run_id").get<std::string>();
        record.seconds = stages.at("total_seconds").get<double>();
    } catch (const json::exception& e) {
        throw InputError((dir / "grasps.json").string(),
                         std::string("is not a grasps file of fcgrasp run: ") + e.what());
    }
}

std::string batch_summary_stem(std::optional<BatchShard> shard) {
    if (!shard) return "summary";
    return "summary-" + std::to_string(shard->index) + "-of-" + std::to_string(shard->count);
}

json batch_summary_json(const std::vector<BatchRecord>& records, const std::string& manifest,
                        std::optional<BatchShard> shard) {
    std::map<std::string, std::size_t> totals = {{"items", records.size()},
                                                 {"complete", 0},
                                                 {"failed", 0},
                                                 {"interrupted", 0},
                                                 {"pending", 0},
                                                 {"ran", 0},
                                                 {"skipped", 0}};
    json items = json::array();
    for (const BatchRecord& r : records) {
        ++totals[r.status];
        ++totals[r.ran ? "ran" : (r.status == "complete" ? "skipped" : "pending_or_none")];
        items.push_back(record_json(r));
    }
    totals.erase("pending_or_none");
    return {{"format", "fcgrasp.batch-summary/1"},
            {"manifest", manifest},
            {"shard", shard ? json{{"index", shard->index}, {"count", shard->count}} : json()},
            {"totals", totals},
            {"items", items}};
}

std::string batch_summary_csv(const std::vector<BatchRecord>& records) {
    std::ostringstream csv;
    csv << "index,item,name,status,ran,exit_code,points,grasps_found,grasps_written,best_epsilon,"
           "reason,seconds,wall_seconds,run_id\n";
    for (const BatchRecord& r : records)
        csv << r.index << "," << csv_field(r.item) << "," << csv_field(r.name) << "," << r.status
            << "," << (r.ran ? "yes" : "no") << ","
            << (r.exit_code ? std::to_string(*r.exit_code) : "") << "," << r.points << ","
            << r.grasps_found << "," << r.grasps_written << ","
            << (r.best_epsilon ? number_text(*r.best_epsilon) : "") << "," << csv_field(r.reason)
            << "," << number_text(r.seconds) << "," << number_text(r.wall_seconds) << ","
            << r.run_id << "\n";
    return csv.str();
}

void write_batch_summary(const std::string& dir, const std::string& stem,
                         const std::vector<BatchRecord>& records, const std::string& manifest,
                         std::optional<BatchShard> shard) {
    const fs::path d(dir);
    write_json_atomically((d / (stem + ".json")).string(),
                          batch_summary_json(records, manifest, shard));
    write_file_atomically((d / (stem + ".csv")).string(), batch_summary_csv(records));
}

std::vector<BatchRecord> read_batch_summary(const std::string& path) {
    const json doc = read_json(path);
    if (field(doc, "format") != "fcgrasp.batch-summary/1" || !field(doc, "items").is_array())
        throw InputError(path,
                         "is not a summary of fcgrasp batch (format "
                         "fcgrasp.batch-summary/1 with items)");
    std::vector<BatchRecord> records;
    for (const json& j : doc["items"]) records.push_back(record_from_json(j, path));
    return records;
}

bool BatchMerge::all_complete() const {
    return missing.empty() && std::all_of(records.begin(), records.end(),
                                          [](const auto& r) { return r.status == "complete"; });
}

namespace {

/// I and N of a shard summary's file name `summary-I-of-N.json`, or nothing.
std::optional<std::pair<std::size_t, std::size_t>> shard_of_summary(const std::string& f) {
    const std::string head = "summary-", mid = "-of-", tail = ".json";
    if (f.size() <= head.size() + mid.size() + tail.size() || f.rfind(head, 0) != 0 ||
        f.compare(f.size() - tail.size(), tail.size(), tail) != 0)
        return std::nullopt;
    const std::string body = f.substr(head.size(), f.size() - head.size() - tail.size());
    const std::size_t at = body.find(mid);
    if (at == std::string::npos) return std::nullopt;
    const std::string i = body.substr(0, at), n = body.substr(at + mid.size());
    const auto digits = [](const std::string& t) {
        return !t.empty() && t.size() < 10 &&
               std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
    };
    if (!digits(i) || !digits(n)) return std::nullopt;
    return std::make_pair(std::stoul(i), std::stoul(n));
}

}  // namespace

BatchMerge merge_batch_summaries(const std::string& dir, std::size_t shards) {
    std::map<std::size_t, std::map<std::size_t, fs::path>> found;  // N → I → file
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (const auto in = shard_of_summary(e.path().filename().string()))
            found[in->second][in->first] = e.path();
    if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
    if (found.empty())
        throw InputError(dir,
                         "holds no shard summary (summary-I-of-N.json); run fcgrasp batch "
                         "--shard I/N -o " +
                             dir + " first");
    if (shards == 0 && found.size() > 1)
        throw InputError(dir, "holds summaries of " + std::to_string(found.size()) +
                                  " shardings; give --shards N to pick one");
    BatchMerge merge;
    merge.shards = shards ? shards : found.begin()->first;
    const auto& files = found[merge.shards];
    std::set<std::string> seen;
    std::string manifest;
    for (std::size_t i = 0; i < merge.shards; ++i) {
        const auto f = files.find(i);
        if (f == files.end()) {
            merge.missing.push_back(i);
            continue;
        }
        if (manifest.empty()) manifest = field(read_json(f->second.string()), "manifest");
        for (BatchRecord& r : read_batch_summary(f->second.string())) {
            if (!seen.insert(r.item).second)
                throw InputError(f->second.string(),
                                 "the item '" + r.item + "' is in another shard's summary too");
            merge.records.push_back(std::move(r));
        }
    }
    if (merge.records.empty() && merge.missing.size() == merge.shards)
        throw InputError(dir,
                         "holds no summary of the " + std::to_string(merge.shards) + " shards");
    std::sort(merge.records.begin(), merge.records.end(),
              [](const BatchRecord& a, const BatchRecord& b) { return a.index < b.index; });
    write_batch_summary(dir, batch_summary_stem(std::nullopt), merge.records, manifest,
                        std::nullopt);
    return merge;
}

}  // namespace fcgrasp
