#include "pipeline/runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "geometry/reachability.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "hand/hand_params.hpp"
#include "hand/hand_view.hpp"
#include "io/cloud_pcd.hpp"
#include "io/grasp_json.hpp"
#include "pipeline/optional_output.hpp"
#include "pipeline/output_folder.hpp"
#include "pipeline/provenance.hpp"
#include "pipeline/source.hpp"
#include "pipeline/sources/depth.hpp"
#include "report/grasps_ply.hpp"
#include "report/report.hpp"
#include "report/report_html.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// The index of the stage `until` names: a stage name (its only occurrence) or an index.
std::size_t until_index(const PipelineConfig& config, const std::string& until) {
    std::optional<std::size_t> found;
    for (std::size_t i = 0; i < config.stages.size(); ++i) {
        if (config.stages[i]->name() != until) continue;
        if (found)
            throw InputError(
                "--until", "stage '" + until + "' appears more than once; give its index instead");
        found = i;
    }
    if (found) return *found;
    char* end = nullptr;
    const long i = std::strtol(until.c_str(), &end, 10);
    if (end && *end == '\0' && !until.empty() && i >= 0 &&
        static_cast<std::size_t>(i) < config.stages.size())
        return static_cast<std::size_t>(i);
    throw InputError("--until", "'" + until + "' is neither a stage of the config nor an index");
}

std::string new_run_id() {
    std::ostringstream id;
    id << std::hex << std::chrono::system_clock::now().time_since_epoch().count() << "-" << std::dec
       << ::getpid();
    return id.str();
}

/// One run of a pipeline: the steps of run_pipeline() and the state they share.
class Run {
  public:
    Run(const PipelineConfig& config, const RunOptions& options)
        : config_(config),
          options_(options),
          start_(Clock::now()),
          run_id_(new_run_id()),
          write_(options.write_outputs) {
        if (write_) {
            output_.emplace(options.output_dir.empty() ? config.output_dir : options.output_dir,
                            run_id_);
            result_.output_dir = output_->target();
        } else if (options.dump_stages) {
            throw InputError("dump_stages", "needs an output folder (write_outputs)");
        }
        last_stage_ = options.until ? until_index(config, *options.until)
                                    : (config.stages.empty() ? 0 : config.stages.size() - 1);
        search_ = options.grasp && !options.until;
        if (options.dump_stages) fs::create_directories(staging() / "stages");
        // The hand before any data: a bad URDF fails in milliseconds, not after the search.
        if (config.grasp.require_hand_feasible.value_or(false) && !config.hand)
            throw InputError("grasp.require_hand_feasible",
                             "= true needs a hand: give `hand:` in the config or --hand "
                             "allegro_right|PATH.urdf");
        if (config.hand && search_)
            hand_ = std::make_shared<const hand::HandModel>(hand::HandModel::load(*config.hand));
    }

    /// The source, with a leading depth_range done at the pixel for depth images.
    void load() {
        SourceOptions source_options;
        fuse_depth_range_ = config_.source["type"].IsScalar() &&
                            config_.source["type"].Scalar() == "depth" && !config_.stages.empty() &&
                            config_.stages[0]->name() == "depth_range";
        if (fuse_depth_range_) {
            const YAML::Node p = config_.stages[0]->resolved();
            source_options.depth_range_m = {p["min"].as<double>(), p["max"].as<double>()};
        }
        const auto t = Clock::now();
        source_ = load_source(config_.source, source_options);
        result_.source_seconds = seconds_since(t);
        cloud_ = std::move(source_.cloud);
        context_.depth_images = std::move(source_.depth_images);
        context_.mesh = source_.mesh;
        context_.object_mask = std::move(source_.object_mask);
        context_.cancel = options_.cancel;
        std::size_t cut = 0;
        if (source_.depth_range_dropped)
            cut = source_.depth_range_dropped->first + source_.depth_range_dropped->second;
        result_.source_points = cloud_.size() + cut;
        result_.source_dropped_non_finite = source_.dropped_non_finite + source_.holes;
        say("source", result_.source_points,
            "source: " + std::to_string(result_.source_points) + " points" +
                (result_.source_dropped_non_finite
                     ? " (" + std::to_string(result_.source_dropped_non_finite) +
                           " invalid dropped)"
                     : ""));
        // A valid source with no points (an all-zero depth image, a mesh of zero-area faces) is
        // not an error: the stages are skipped and the result says why.
        empty_source_ = cloud_.empty() && result_.source_points == 0;
        if (empty_source_ && source_.empty_reason.empty())
            source_.empty_reason =
                "the source gave no valid points: every reading is missing or not finite (a "
                "depth image of zeros has none); check the file and its depth_scale";
    }

    void run_stages() {
        for (std::size_t i = 0; i < config_.stages.size() && i <= last_stage_; ++i) {
            check_cancel();
            const PipelineStage& stage = *config_.stages[i];
            StageRecord rec;
            rec.name = stage.name();
            rec.points_in = i == 0 ? result_.source_points : cloud_.size();
            const auto t = Clock::now();
            try {
                if (empty_source_ || !empty_reason_.empty()) {
                    rec.report.add("skipped_empty_input", 1);
                } else if (i == 0 && fuse_depth_range_) {
                    record_fused_depth_range(rec);
                } else if (per_object_) {
                    run_per_object(stage, rec);
                } else {
                    stage.run(cloud_, context_, rec.report);
                    // Once objects are labelled, each is completed and grasped on its own.
                    per_object_ = cloud_.field(kObjectField) != nullptr;
                }
            } catch (const EmptyResultError& e) {
                // A default pipeline guessed its parameters: an empty result is a result.
                if (!config_.empty_result_is_reason) throw;
                empty_reason_ = e.what() + hint_for(stage.name());
                cloud_ = Cloud{};
                rec.report.add("removed_every_point", 1);
                say(rec.name, 0, "warning: " + empty_reason_);
            }
            rec.seconds = seconds_since(t);
            rec.points_out = cloud_.size();
            std::string summary;
            for (const auto& [k, v] : rec.report.notes)
                if (k == "summary") summary = "; " + v;
            say(rec.name, rec.points_out,
                rec.name + ": " + std::to_string(rec.points_in) + " -> " +
                    std::to_string(rec.points_out) + " points" + summary);
            for (const auto& [k, v] : rec.report.notes)
                if (k == "warning")
                    say(rec.name, rec.points_out, "warning: " + rec.name + ": " + v);
            if (options_.dump_stages) dump(i, rec.name);
            result_.stages.push_back(std::move(rec));
        }
    }

    bool search_wanted() const { return search_; }

    /// The grasp search on the final points, and grasps.json, grasps.ply and report.png.
    void search_and_write_grasps() {
        if (!empty_source_ && empty_reason_.empty() &&
            (!cloud_.has_normals() || !cloud_.normals_inward))
            throw InputError(config_.path.empty() ? "grasp" : config_.path,
                             "the search needs inward normals and the source has none; end the "
                             "stages with estimate_normals and orient_normals");
        SurfacePoints points;
        points.positions = to_double(cloud_.positions);
        points.normals = to_double(cloud_.normals);
        say("grasp", points.size(),
            "grasp: searching " + std::to_string(points.size()) + " points" +
                (per_object_ ? " of " + std::to_string(object_ids().size()) + " objects" : ""));
        nlohmann::json doc = per_object_          ? search_objects(points)
                             : points.size() >= 4 ? search(points, config_.grasp, cloud_)
                                                  : empty_document(points);
        check_cancel();
        doc["run_id"] = run_id_;
        // The provenance, the PLY and the picture are best effort: a failure is a warning in
        // grasps.json, which is therefore written last, and never costs the grasps.
        std::vector<std::string> warnings;
        doc["provenance"] = nullptr;
        write_optional_output(
            "provenance", [&] { doc["provenance"] = provenance(config_); }, warnings);
        std::string written = "grasps.json";
        if (write_ && points.size() > 0) {
            const auto ply = [&] {
                write_grasps_ply((staging() / "grasps.ply").string(), points.positions,
                                 points.normals, doc);
            };
            if (write_optional_output("grasps.ply", ply, warnings)) written += ", grasps.ply";
            const auto picture = [&] {
                write_report_png((staging() / "report.png").string(), points.positions,
                                 points.normals, doc, ReportOptions{}, inferred_mask());
            };
            if (write_optional_output("report.png", picture, warnings)) written += ", report.png";
            const auto page = [&] {
                HtmlReportInput in;
                in.title = config_.path.empty() ? std::string("fcgrasp run")
                                                : fs::path(config_.path).filename().string();
                in.document = &doc;
                in.positions = &points.positions;
                in.normals = &points.normals;
                in.inferred = inferred_mask();
                in.context = context_.dense_positions;
                if (hand_) in.hand = hand::viewer_hand(*hand_, doc);
                write_report_html((staging() / "report.html").string(), in);
            };
            if (write_optional_output("report.html", page, warnings)) written += ", report.html";
        }
        doc["warnings"] = warnings;
        if (write_) {
            write_json_atomically((staging() / "grasps.json").string(), doc);
            for (const std::string& w : warnings) say("outputs", points.size(), "warning: " + w);
            say("outputs", points.size(), "outputs: " + written);
        }
        result_.grasps_document = std::move(doc);
    }

    /// points.pcd, config.resolved.yaml and stages.json, then the folder swap.
    RunResult finish() {
        check_cancel();
        result_.total_seconds = seconds_since(start_);
        result_.stages_document = stages_document();
        if (write_) {
            write_cloud_pcd((staging() / "points.pcd").string(), cloud_,
                            "fcgrasp run_id " + run_id_);
            // The objects' pixels, also without the search (--no-grasp, --until).
            if (context_.object_labels)
                write_label_png((staging() / "objects.png").string(), *context_.object_labels);
            {
                std::ofstream yaml(staging() / "config.resolved.yaml");
                yaml << "# fcgrasp run_id " << run_id_ << "\n";
                if (!config_.note.empty()) yaml << "# " << config_.note << "\n";
                yaml << config_.resolved << "\n";
            }
            std::ofstream(staging() / "stages.json") << result_.stages_document.dump(1) << "\n";
            output_->commit();
        }
        result_.cloud = std::move(cloud_);
        result_.context = std::move(context_);
        return std::move(result_);
    }

  private:
    fs::path staging() const { return fs::path(output_->staging()); }

    void check_cancel() const {
        if (options_.cancel && options_.cancel->load()) throw InputError("interrupted", "stopped");
    }

    void say(const std::string& step, std::size_t points, const std::string& line) const {
        if (!options_.progress) return;
        RunProgress p;
        p.step = step;
        p.points = points;
        p.elapsed_s = seconds_since(start_);
        p.message = line;
        options_.progress(p);
    }

    /// depth_range was applied during back-projection; its record carries what it dropped.
    void record_fused_depth_range(StageRecord& rec) const {
        const auto [near, far] = *source_.depth_range_dropped;
        rec.report.add("near_dropped", static_cast<double>(near));
        rec.report.add("far_dropped", static_cast<double>(far));
        rec.report.add("along_optical_axis", 1);
        rec.report.add("done_in_source", 1);
        if (cloud_.empty()) {
            throw EmptyResultError("depth_range",
                                   "removed every point (" + std::to_string(rec.points_in) +
                                       " in): " + std::to_string(near) + " nearer than min, " +
                                       std::to_string(far) +
                                       " farther than max (metres along the optical axis)");
        }
    }

    void dump(std::size_t i, const std::string& name) const {
        std::ostringstream file;
        file << std::setw(2) << std::setfill('0') << i << "_" << name << ".pcd";
        write_cloud_pcd((staging() / "stages" / file.str()).string(), cloud_);
    }

    /// The object ids of the cloud, in the order segment_objects listed them.
    std::vector<std::uint32_t> object_ids() const {
        std::vector<std::uint32_t> ids;
        const std::vector<float>* field = cloud_.field(kObjectField);
        if (!field) return ids;
        // The ids present: a sorted copy, not a table indexed by whatever value the field holds.
        std::vector<float> present(field->begin(), field->end());
        std::sort(present.begin(), present.end());
        present.erase(std::unique(present.begin(), present.end()), present.end());
        for (const ObjectInfo& o : context_.objects)
            if (std::binary_search(present.begin(), present.end(), static_cast<float>(o.id)))
                ids.push_back(o.id);
        return ids;
    }

    /// Per object, the indices of its points in cloud_ (ascending).
    std::vector<std::uint32_t> object_indices(const Cloud& cloud, std::uint32_t id) const {
        std::vector<std::uint32_t> idx;
        const std::vector<float>& field = *cloud.field(kObjectField);
        for (std::uint32_t i = 0; i < field.size(); ++i)
            if (static_cast<std::uint32_t>(field[i]) == id) idx.push_back(i);
        return idx;
    }

    /// One stage on each object's points apart (after segment_objects): the clouds are put back
    /// together in object order. An object the stage empties is dropped, with the reason.
    void run_per_object(const PipelineStage& stage, StageRecord& rec) {
        std::vector<Cloud> parts;
        for (const std::uint32_t id : object_ids()) {
            check_cancel();
            Cloud part = cloud_.subset(object_indices(cloud_, id));
            StageReport report;
            try {
                stage.run(part, context_, report);
            } catch (const EmptyResultError& e) {
                object_reasons_[id] = stage.name() + ": " + e.what();
                report.add("removed_every_point", 1);
                part = Cloud{};
            }
            nlohmann::json entry = {{"object", id}, {"points_out", part.size()}};
            for (const auto& [k, v] : report.counters) entry[k] = v;
            for (const auto& [k, v] : report.notes) entry[k] = v;
            rec.per_object.push_back(entry);
            object_reports_[stage.name()][id] = report;
            if (!part.empty()) parts.push_back(std::move(part));
        }
        // One object: its report is the stage's, as without objects.
        if (rec.per_object.size() == 1) rec.report = object_reports_[stage.name()].begin()->second;
        if (parts.empty()) throw EmptyResultError(stage.name(), "removed every object's points");
        cloud_ = merge_objects(std::move(parts));
    }

    /// The clouds of several objects (one sensor table) as one: a field one part lacks is
    /// added with its neutral value there (`observed` 1, others 0).
    static Cloud merge_objects(std::vector<Cloud> parts) {
        Cloud out;
        out.sensors = parts.front().sensors;
        bool normals = true, inward = true, ids = false;
        std::vector<std::string> names;
        for (const Cloud& c : parts) {
            normals = normals && c.has_normals();
            inward = inward && c.normals_inward;
            ids = ids || !c.sensor_ids.empty();
            for (const PointField& f : c.fields)
                if (std::find(names.begin(), names.end(), f.name) == names.end())
                    names.push_back(f.name);
        }
        for (const std::string& name : names) out.fields.push_back({name, {}});
        for (Cloud& c : parts) {
            out.positions.insert(out.positions.end(), c.positions.begin(), c.positions.end());
            if (normals) out.normals.insert(out.normals.end(), c.normals.begin(), c.normals.end());
            if (ids) {
                if (c.sensor_ids.empty()) c.sensor_ids.assign(c.size(), 0);
                out.sensor_ids.insert(out.sensor_ids.end(), c.sensor_ids.begin(),
                                      c.sensor_ids.end());
            }
            for (PointField& f : out.fields) {
                const std::vector<float>* v = c.field(f.name);
                if (v)
                    f.values.insert(f.values.end(), v->begin(), v->end());
                else
                    f.values.insert(f.values.end(), c.size(), f.name == "observed" ? 1.0f : 0.0f);
            }
        }
        out.normals_inward = normals && inward;
        return out;
    }

    /// One search per object, its share of the run's time budget each, merged into one
    /// fcgrasp.grasps/2 document: `objects`, and per grasp its `object` (indices into the points
    /// of every object, as points.pcd).
    nlohmann::json search_objects(const SurfacePoints& all) {
        const std::vector<std::uint32_t> ids = object_ids();
        const PlanParams base = config_.grasp;
        const double budget = base.search.time_budget_s;
        const auto t0 = Clock::now();
        std::vector<ObjectDocument> docs;
        std::vector<nlohmann::json> entries;
        std::optional<PlanResult> first;
        for (std::size_t k = 0; k < ids.size(); ++k) {
            check_cancel();
            ObjectDocument od;
            od.id = ids[k];
            od.indices = object_indices(cloud_, od.id);
            const Cloud part = cloud_.subset(od.indices);
            SurfacePoints points;
            points.positions = to_double(part.positions);
            points.normals = to_double(part.normals);
            PlanParams plan = base;
            // The run's budget is shared: each object gets an equal part of what is left.
            if (budget > 0.0)
                plan.search.time_budget_s = std::max(
                    0.05, (budget - seconds_since(t0)) / static_cast<double>(ids.size() - k));
            od.doc = points.size() >= 4 ? search(points, plan, part) : empty_document(points);
            if (result_.grasps && !first) first = result_.grasps;
            entries.push_back(object_entry(od.id, part));
            say("grasp", points.size(),
                "object " + std::to_string(od.id) + ": " + std::to_string(points.size()) +
                    " points (" + std::to_string(o_inferred(part)) + " inferred), " +
                    std::to_string(od.doc["grasps"].size()) + " grasps" +
                    (od.doc.contains("reason") ? " (" + od.doc["reason"].get<std::string>() + ")"
                                               : ""));
            docs.push_back(std::move(od));
        }
        // Objects dropped before the search (their completion or sampling emptied them).
        std::vector<std::pair<std::uint32_t, std::string>> dropped(object_reasons_.begin(),
                                                                   object_reasons_.end());
        for (const auto& [id, why] : dropped) entries.push_back(object_entry(id, Cloud{}));
        if (first) result_.grasps = first;
        nlohmann::json doc = merge_object_documents(std::move(docs), all.size(), dropped);
        // What segment_objects and the completion said of each object.
        for (std::size_t k = 0; k < entries.size(); ++k)
            for (auto& [key, value] : entries[k].items()) doc["objects"][k][key] = value;
        doc["stats"]["total_s"] = seconds_since(t0);
        if (doc["objects"].size() == 1)
            doc["stats"]["completion"] = doc["objects"][0]["completion"];
        return doc;
    }

    static std::size_t o_inferred(const Cloud& part) {
        std::size_t n = 0;
        if (const std::vector<float>* observed = part.field("observed"))
            for (const float f : *observed) n += f < 0.5f;
        return n;
    }

    /// An object's entry of grasps.json: what segment_objects found and what the later stages
    /// (its completion) made of it.
    nlohmann::json object_entry(std::uint32_t id, const Cloud& part) const {
        nlohmann::json o = {{"id", id}};
        for (const ObjectInfo& info : context_.objects) {
            if (info.id != id) continue;
            o["centroid"] = {info.centroid.x(), info.centroid.y(), info.centroid.z()};
            o["extent"] = {info.extent.x(), info.extent.y(), info.extent.z()};
            o["points_segmented"] = info.points;
            o["pixel_box"] = info.pixel_box ? nlohmann::json(*info.pixel_box) : nlohmann::json();
        }
        const std::size_t inferred = o_inferred(part);
        o["points_seen"] = part.size() - inferred;
        o["points_inferred"] = inferred;
        const auto rep = object_reports_.find("complete_symmetry");
        if (rep != object_reports_.end() && rep->second.count(id)) {
            nlohmann::json completion = nlohmann::json::object();
            for (const auto& [k, v] : rep->second.at(id).counters) completion[k] = v;
            for (const auto& [k, v] : rep->second.at(id).notes)
                if (k != "summary") completion[k] = v;
            o["completion"] = std::move(completion);
        } else {
            o["completion"] = nullptr;
        }
        return o;
    }

    nlohmann::json search(const SurfacePoints& points, PlanParams plan, const Cloud& cloud) {
        plan.search.cancel = options_.cancel;
        if (options_.progress)
            plan.search.progress = [&](const SearchProgress& sp) {
                options_.progress(search_progress(sp, points.size(), seconds_since(start_)));
            };
        // Per-point finger reachability against the dense scene points and the table.
        ReachabilityParams reach;
        reach.finger_length =
            plan.hand.finger_length > 0 ? plan.hand.finger_length : 0.5 * points_diagonal(points);
        plan.hand.finger_length = reach.finger_length;
        std::vector<std::uint8_t> reachable;
        if (reach.finger_length > 0)
            reachable = contact_reachability(
                points.positions, points.normals,
                context_.dense_positions.empty() ? cloud.positions : context_.dense_positions,
                context_.support_plane, reach);
        // The edge limit above the points' noise floor (HandParams::max_surface_variation).
        if (const std::vector<float>* variation = cloud.field(kSurfaceVariationField))
            plan.hand.max_surface_variation =
                edge_limit(plan.hand.max_surface_variation, *variation);
        const std::vector<std::uint8_t> flags = point_flags(plan, cloud);
        if (hand_) attach_hand(plan, points);
        result_.grasps = plan_grasps(points, plan, reachable, flags);
        const PlanStats& st = result_.grasps->stats;
        say("grasp", points.size(),
            "grasp: " + std::to_string(st.num_grasps) + " grasps found, " +
                std::to_string(result_.grasps->grasps.size()) + " in the output" +
                stopped_note(plan, st));
        nlohmann::json doc = grasps_document(points, plan, *result_.grasps, flags);
        // The table the run found (remove_plane): n·x + d = 0, n towards the sensor side.
        if (context_.support_plane)
            doc["support_plane"] = {
                context_.support_plane->normal.x(), context_.support_plane->normal.y(),
                context_.support_plane->normal.z(), context_.support_plane->offset};
        // The completion the grasps rest on (issue 10): what complete_symmetry said of this view.
        for (const StageRecord& rec : result_.stages) {
            if (rec.name != "complete_symmetry") continue;
            nlohmann::json completion = nlohmann::json::object();
            for (const auto& [k, v] : rec.report.counters) completion[k] = v;
            for (const auto& [k, v] : rec.report.notes)
                if (k != "summary") completion[k] = v;
            doc["stats"]["completion"] = std::move(completion);
        }
        return doc;
    }

    /// The hand's predicate for one search (issue 27): what it must not penetrate is the
    /// searched points (seen and completed), the dense scene points and the support plane, or
    /// for a mesh input the mesh's triangles. The hand filters' distances it implies
    /// (hand::derived_hand_params) where the config left them 0.
    void attach_hand(PlanParams& plan, const SurfacePoints& points) const {
        auto obstacles = std::make_shared<hand::Obstacles>();
        if (context_.mesh) {
            obstacles->add_triangles(context_.mesh->vertices, context_.mesh->faces);
        } else {
            obstacles->add_points(points.positions);
            if (!context_.dense_positions.empty()) {
                std::vector<Eigen::Vector3d> dense(context_.dense_positions.size());
                for (std::size_t i = 0; i < dense.size(); ++i)
                    dense[i] = context_.dense_positions[i].cast<double>();
                obstacles->add_points(dense);
            }
        }
        if (context_.support_plane)
            obstacles->set_table(Eigen::Vector4d(
                context_.support_plane->normal.x(), context_.support_plane->normal.y(),
                context_.support_plane->normal.z(), context_.support_plane->offset));
        obstacles->finish();
        hand::attach_hand(plan, hand_, std::move(obstacles));
    }

    /// Per point, 1 where its `observed` field is 0 (inferred); empty without the field.
    std::vector<std::uint8_t> inferred_mask() const {
        std::vector<std::uint8_t> mask;
        if (const std::vector<float>* observed = cloud_.field("observed")) {
            mask.resize(observed->size());
            for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = (*observed)[i] < 0.5f;
        }
        return mask;
    }

    /// Per point, its PointFlag bits for plan_grasps: kPointFacingSensor when it was observed (no
    /// "observed" field, or observed = 1) by a sensor whose position is known and its inward
    /// normal faces that sensor by more than the grazing margin (impossible for a seen surface);
    /// kPointDoubtfulOrientation when its orientation_confidence is below
    /// grasp.min_orientation_confidence; kPointInferred where its `observed` field is 0 (e.g.
    /// completed by complete_symmetry); kPointOnEdge where its surface_variation is above
    /// grasp.max_surface_variation (as resolved by search()).
    std::vector<std::uint8_t> point_flags(const PlanParams& plan, const Cloud& points) const {
        std::vector<std::uint8_t> flags;
        if (!points.has_normals()) return flags;
        const std::vector<float>* confidence = points.field(kOrientationConfidenceField);
        const float min_confidence = static_cast<float>(plan.hand.min_orientation_confidence);
        const std::vector<float>* observed = points.field("observed");
        const bool edges =
            points.field(kSurfaceVariationField) && plan.hand.max_surface_variation > 0.0;
        if (!points.has_sensors() && !observed && !(confidence && min_confidence > 0.0f) && !edges)
            return flags;
        const float grazing = static_cast<float>(std::sin(kSensorGrazingDeg * M_PI / 180.0));
        flags.assign(points.size(), 0);
        const std::vector<float>* variation = points.field(kSurfaceVariationField);
        const float max_variation = static_cast<float>(plan.hand.max_surface_variation);
        for (std::size_t i = 0; i < points.size(); ++i) {
            if (confidence && min_confidence > 0.0f && (*confidence)[i] < min_confidence)
                flags[i] |= kPointDoubtfulOrientation;
            if (variation && max_variation > 0.0f && (*variation)[i] > max_variation)
                flags[i] |= kPointOnEdge;
            if (observed && (*observed)[i] < 0.5f) {
                flags[i] |= kPointInferred;
                continue;
            }
            if (!points.has_sensors()) continue;
            if (!points.sensor_of(i).position_known) continue;
            // Beyond the grazing margin, as orient_normals' sensor rule (kSensorGrazingDeg).
            const Eigen::Vector3f o = points.sensor_of(i).origin().cast<float>();
            const float c =
                points.normals[i].normalized().dot((points.positions[i] - o).normalized());
            if (c < -grazing) flags[i] |= kPointFacingSensor;
        }
        return flags;
    }

    static std::string stopped_note(const PlanParams& plan, const PlanStats& st) {
        if (st.stopped_early == "grasp_limit")
            return "; stopped early at grasp.max_grasps_in_memory = " +
                   std::to_string(plan.search.max_grasps_in_memory) +
                   " grasps (memory): raise it, or bound the run with grasp.max_grasps or "
                   "grasp.time_budget_s";
        if (!st.stopped_early.empty() && st.search.work_items > 0)
            return "; stopped early: " + st.stopped_early + " after " +
                   std::to_string(st.search.work_items_done) + " of " +
                   std::to_string(st.search.work_items) + " work items, best cells first" +
                   (st.ranking_exact ? "" : "; the ranking was cut short too");
        if (!st.stopped_early.empty())
            return "; stopped early: " + st.stopped_early + " (the first " +
                   std::to_string(st.search.cells_completed) + " of " +
                   std::to_string(st.search.top_level_cells) + " top-level cells)";
        return "";
    }

    /// What to change when a default pipeline's stage removed every point.
    std::string hint_for(const std::string& stage) const {
        if (stage == "depth_range")
            return "; if the depth image is not in millimetres give its scale (--depth-scale "
                   "5000 for TUM-style depth, 1000 for millimetres), or widen the range "
                   "(--set stages.depth_range.max=...)";
        if (stage == "remove_plane")
            return "; the scene may be one plane, or the depth decoded wrongly (check "
                   "--depth-scale)";
        return "; loosen this stage in config.resolved.yaml and run that";
    }

    nlohmann::json empty_document(const SurfacePoints& points) const {
        const std::string why =
            !empty_reason_.empty() ? empty_reason_
            : !source_.empty_reason.empty()
                ? source_.empty_reason
                : "only " + std::to_string(points.size()) +
                      " points reached the search; it needs at least 4: loosen the stages' "
                      "filters or check the source";
        return {{"format", "fcgrasp.grasps/1"},
                {"units", "m"},
                {"grasps", nlohmann::json::array()},
                {"stats", {{"num_points", points.size()}, {"num_grasps", 0}}},
                {"reason", why}};
    }

    nlohmann::json stages_document() const {
        nlohmann::json stages = nlohmann::json::array();
        for (const StageRecord& rec : result_.stages) {
            nlohmann::json s = {{"name", rec.name},
                                {"points_in", rec.points_in},
                                {"points_out", rec.points_out},
                                {"seconds", rec.seconds}};
            for (const auto& [k, v] : rec.report.counters) s[k] = v;
            for (const auto& [k, v] : rec.report.notes) s[k] = v;
            if (!rec.per_object.empty()) s["objects"] = rec.per_object;
            stages.push_back(s);
        }
        return {{"run_id", run_id_},
                {"source",
                 {{"points", result_.source_points},
                  {"dropped_non_finite", source_.dropped_non_finite},
                  {"holes", source_.holes},
                  {"dropped_degenerate_faces", source_.dropped_degenerate_faces},
                  {"sensors", cloud_.sensors.size()},
                  {"seconds", result_.source_seconds}}},
                {"stages", stages},
                {"total_seconds", result_.total_seconds}};
    }

    const PipelineConfig& config_;
    std::shared_ptr<const hand::HandModel> hand_;  // config_.hand, loaded once
    const RunOptions& options_;
    const Clock::time_point start_;
    const std::string run_id_;
    const bool write_;
    std::optional<OutputFolder> output_;  ///< when writing
    std::size_t last_stage_ = 0;
    bool search_ = true, fuse_depth_range_ = false, empty_source_ = false;
    std::string empty_reason_;  ///< a default pipeline's stage removed every point
    bool per_object_ = false;   ///< the cloud has objects: later stages and the search per object
    std::map<std::uint32_t, std::string> object_reasons_;  ///< objects a stage emptied, why
    /// Per stage run per object, each object's report.
    std::map<std::string, std::map<std::uint32_t, StageReport>> object_reports_;
    SourceResult source_;
    Cloud cloud_;
    PipelineContext context_;
    RunResult result_;
};

}  // namespace

RunProgress search_progress(const SearchProgress& sp, std::size_t points, double elapsed_s) {
    RunProgress p;
    p.step = "search";
    p.points = points;
    p.grasps = sp.grasps;
    p.cells_fraction = sp.cells_total ? static_cast<double>(sp.cells_done) / sp.cells_total : 1.0;
    p.elapsed_s = elapsed_s;
    p.message = "search: " + std::to_string(sp.cells_done) + "/" + std::to_string(sp.cells_total) +
                " cells, " + std::to_string(sp.grasps) + " grasps";
    return p;
}

RunResult run_pipeline(const PipelineConfig& config, const RunOptions& options) {
    Run run(config, options);
    run.load();
    run.run_stages();
    if (run.search_wanted()) run.search_and_write_grasps();
    return run.finish();
}

}  // namespace fcgrasp
