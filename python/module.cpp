// The extension module fcgrasp._fcgrasp: the C++ library on numpy arrays. The Python package
// (python/fcgrasp/__init__.py) gives it its public, keyword-argument face.
//
// Every long call runs the C++ work on a worker thread with the GIL released while the calling
// thread waits, wakes every 50 ms to hand progress events to the Python callback and to run
// Python's signal handlers (PyErr_CheckSignals): Ctrl-C then sets the work's cancel flag, the
// work stops at its next poll, and KeyboardInterrupt is raised. InputError (the CLI's exit 2)
// becomes ValueError, or FileNotFoundError for a missing file; other C++ errors (exit 1)
// RuntimeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "arrays.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"
#include "grasp/quality.hpp"
#include "hand/hand_params.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "pipeline/config.hpp"
#include "pipeline/default_config.hpp"
#include "pipeline/provenance.hpp"
#include "pipeline/registry.hpp"
#include "pipeline/runner.hpp"
#include "pipeline/source.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp::python {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;
using Emit = std::function<void(Json)>;

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// ---- JSON <-> Python and YAML -------------------------------------------------------------

py::object to_python(const Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

/// JSON text is YAML, so a dict reaches the parsers the YAML files do.
YAML::Node to_yaml(const Json& j) {
    if (j.is_null() || (j.is_object() && j.empty())) return YAML::Node();
    return YAML::Load(j.dump());
}

// ---- errors -------------------------------------------------------------------------------

bool names_missing_file(const InputError& e) {
    const std::string& m = e.message();
    const bool says = m.rfind("file not found", 0) == 0 || m.rfind("no such file", 0) == 0 ||
                      m.find("No such file") != std::string::npos ||
                      m == "cannot open the config file";
    std::error_code ec;
    return says && !e.subject().empty() && !fs::exists(e.subject(), ec);
}

void translate(std::exception_ptr p) {
    try {
        if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
        const std::string text = e.subject() + ": " + e.message();
        PyErr_SetString(names_missing_file(e) ? PyExc_FileNotFoundError : PyExc_ValueError,
                        text.c_str());
    }
}

// ---- running C++ work with the GIL released ------------------------------------------------

/// Runs work(cancel, emit) on a worker thread (see the file's comment). `progress`, unless
/// None, is called with each event emitted, as a dict.
template <class F>
auto run_released(F&& work, const py::object& progress)
    -> decltype(work(std::declval<const std::atomic<bool>&>(), std::declval<const Emit&>())) {
    using R = decltype(work(std::declval<const std::atomic<bool>&>(), std::declval<const Emit&>()));
    std::atomic<bool> cancel{false};
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::vector<Json> events;
    const Emit emit = [&](Json e) {
        const std::lock_guard<std::mutex> lock(m);
        events.push_back(std::move(e));
        cv.notify_all();
    };
    std::optional<R> out;
    std::exception_ptr error;
    std::thread worker([&] {
        try {
            out.emplace(work(cancel, emit));
        } catch (...) {
            error = std::current_exception();
        }
        const std::lock_guard<std::mutex> lock(m);
        done = true;
        cv.notify_all();
    });
    std::optional<py::error_already_set> python_error;
    for (bool finished = false; !finished;) {
        std::vector<Json> batch;
        {
            py::gil_scoped_release release;
            std::unique_lock<std::mutex> lock(m);
            cv.wait_for(lock, std::chrono::milliseconds(50),
                        [&] { return done || !events.empty(); });
            batch.swap(events);
            finished = done;
        }
        if (python_error) continue;  // already stopping: only wait for the worker
        try {
            if (!progress.is_none())
                for (const Json& e : batch) progress(to_python(e));
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        } catch (py::error_already_set& e) {
            python_error.emplace(std::move(e));
            cancel = true;
        }
    }
    {
        py::gil_scoped_release release;
        worker.join();
    }
    if (python_error) throw *python_error;  // KeyboardInterrupt, or the callback's exception
    if (error) std::rethrow_exception(error);
    return std::move(*out);
}

Json progress_event(const RunProgress& p) {
    return {{"step", p.step},           {"points", p.points},
            {"grasps", p.grasps},       {"cells_fraction", p.cells_fraction},
            {"elapsed_s", p.elapsed_s}, {"message", p.message}};
}

// ---- Cloud ----------------------------------------------------------------------------------

/// A cloud with the pipeline context the stages that made it left (depth images, the support
/// plane, the dense points), so stages can be chained from Python as in a run.
struct PyCloud {
    Cloud cloud;
    PipelineContext context;
    Json report = Json::object();  ///< what the stage that made it reported
};

std::shared_ptr<PyCloud> make_cloud(const py::object& positions, const py::object& normals,
                                    bool normals_inward, const py::object& fields,
                                    const py::object& viewpoint) {
    auto c = std::make_shared<PyCloud>();
    c->cloud.positions = read_rows3f(positions, "positions");
    const std::size_t n = c->cloud.size();
    if (!normals.is_none()) {
        c->cloud.normals = read_rows3f(normals, "normals");
        if (c->cloud.normals.size() != n)
            throw InputError("normals", "has " + std::to_string(c->cloud.normals.size()) +
                                            " rows; expected one a point (" + std::to_string(n) +
                                            ")");
        for (std::size_t i = 0; i < n; ++i) {
            const float len = c->cloud.normals[i].norm();
            if (!(len > 1e-6f))
                throw InputError("normals", "row " + std::to_string(i) + " has zero length");
            c->cloud.normals[i] /= len;
        }
        c->cloud.normals_inward = normals_inward;
    } else if (normals_inward) {
        throw InputError("normals_inward", "is True but no normals were given");
    }
    if (!fields.is_none()) {
        for (const auto& kv : fields.cast<py::dict>()) {
            const std::string name = py::str(kv.first).cast<std::string>();
            c->cloud.fields.push_back({name, read_values(kv.second, "fields['" + name + "']", n)});
        }
    }
    if (!viewpoint.is_none()) {
        const std::vector<Eigen::Vector3d> v = read_rows3d(
            py::module_::import("numpy").attr("reshape")(viewpoint, py::make_tuple(1, 3)),
            "viewpoint");
        Sensor s;
        s.T_world_sensor.translation() = v[0];
        c->cloud.sensors.push_back(s);
    }
    return c;
}

py::list sensors_of(const Cloud& cloud) {
    py::list out;
    for (const Sensor& s : cloud.sensors) {
        py::dict d;
        const Eigen::Matrix4d T = s.T_world_sensor.matrix();
        double* data = nullptr;
        py::array_t<double> pose = new_doubles({4, 4}, &data);
        for (int r = 0; r < 4; ++r)
            for (int k = 0; k < 4; ++k) data[r * 4 + k] = T(r, k);
        d["T_world_sensor"] = pose;
        d["origin"] = py::make_tuple(s.origin().x(), s.origin().y(), s.origin().z());
        d["has_axis"] = s.has_axis;
        d["position_known"] = s.position_known;
        if (s.intrinsics)
            d["intrinsics"] =
                py::dict(py::arg("fx") = s.intrinsics->fx, py::arg("fy") = s.intrinsics->fy,
                         py::arg("cx") = s.intrinsics->cx, py::arg("cy") = s.intrinsics->cy);
        out.append(d);
    }
    return out;
}

// ---- grasps ---------------------------------------------------------------------------------

/// A plan's result with numpy arrays built once, and its grasps.json document.
struct PyGrasps {
    SurfacePoints points;
    std::vector<std::uint8_t> flags;
    PlanParams params;
    PlanResult result;
    std::optional<Json> run_document;  ///< a run's document as written (provenance, run id)
    Json summary;                      ///< the document without its grasps
    py::object indices, positions, normals, epsilon, score, forces, concurrency_points,
        has_concurrency_point, origin, observed, num_inferred, reachable;
    /// With a hand (issue 27): per grasp, feasible, the tip index per contact, the palm pose,
    /// the joints, the pre-grasp joints (NaN rows where there is none), tip error, clearance.
    py::object hand_feasible, hand_fingers, hand_palm_pose, hand_joints, hand_pregrasp_joints,
        hand_tip_error, hand_clearance;
    py::dict timings;

    Json document() const {
        return run_document ? *run_document : grasps_document(points, params, result, flags);
    }
};

void fill_hand_arrays(PyGrasps& g) {
    const auto G = static_cast<py::ssize_t>(g.result.grasps.size());
    const HandInfo* info = g.params.hand_info.get();
    for (py::object* o : {&g.hand_feasible, &g.hand_fingers, &g.hand_palm_pose, &g.hand_joints,
                          &g.hand_pregrasp_joints, &g.hand_tip_error, &g.hand_clearance})
        *o = py::none();
    // A run's grasps carry their placements; its PlanParams (the config's) have no hand_info.
    py::ssize_t J = info ? static_cast<py::ssize_t>(info->joint_names.size()) : -1;
    for (const PlannedGrasp& pg : g.result.grasps)
        if (J < 0 && pg.hand && !pg.hand->joints.empty())
            J = static_cast<py::ssize_t>(pg.hand->joints.size());
    const bool any = info || std::any_of(g.result.grasps.begin(), g.result.grasps.end(),
                                         [](const PlannedGrasp& pg) { return pg.hand != nullptr; });
    if (!any) return;
    if (J < 0) J = 0;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    py::array_t<bool> feasible({G});
    py::array_t<std::int64_t> fingers({G, py::ssize_t{4}});
    double *pose, *joints, *pre, *err, *clear;
    py::array_t<double> palm = new_doubles({G, 7}, &pose);
    py::array_t<double> q = new_doubles({G, J}, &joints);
    py::array_t<double> q0 = new_doubles({G, J}, &pre);
    py::array_t<double> tip_error = new_doubles({G}, &err);
    py::array_t<double> clearance = new_doubles({G}, &clear);
    for (py::ssize_t k = 0; k < G; ++k) {
        const HandPlacement* h = g.result.grasps[static_cast<std::size_t>(k)].hand.get();
        const bool has = h && static_cast<py::ssize_t>(h->joints.size()) == J;
        feasible.mutable_data()[k] = h && h->feasible();
        for (int i = 0; i < 4; ++i) fingers.mutable_data()[k * 4 + i] = has ? h->fingers[i] : -1;
        for (int i = 0; i < 7; ++i) pose[k * 7 + i] = has ? h->palm_pose[i] : nan;
        for (py::ssize_t j = 0; j < J; ++j) {
            joints[k * J + j] = has ? h->joints[static_cast<std::size_t>(j)] : nan;
            pre[k * J + j] = has && static_cast<py::ssize_t>(h->pregrasp_joints.size()) == J
                                 ? h->pregrasp_joints[static_cast<std::size_t>(j)]
                                 : nan;
        }
        err[k] = has ? h->tip_error : nan;
        clear[k] = has ? h->clearance : nan;
    }
    g.hand_feasible = feasible;
    g.hand_fingers = fingers;
    g.hand_palm_pose = palm;
    g.hand_joints = q;
    g.hand_pregrasp_joints = q0;
    g.hand_tip_error = tip_error;
    g.hand_clearance = clearance;
}

void fill_arrays(PyGrasps& g) {
    const auto G = static_cast<py::ssize_t>(g.result.grasps.size());
    py::array_t<std::int64_t> idx({G, py::ssize_t{4}});
    auto* ip = idx.mutable_data();
    double *pos, *nor, *eps, *sc, *frc, *con;
    py::array_t<double> positions = new_doubles({G, 4, 3}, &pos);
    py::array_t<double> normals = new_doubles({G, 4, 3}, &nor);
    py::array_t<double> epsilon = new_doubles({G}, &eps);
    py::array_t<double> score = new_doubles({G}, &sc);
    py::array_t<double> forces = new_doubles({G, 4, 3}, &frc);
    py::array_t<double> concurrency = new_doubles({G, 3}, &con);
    py::array_t<bool> has_con({G});
    auto* hc = has_con.mutable_data();
    // The origin as fixed-width unicode ("search", "random", "refined"): numpy's '<U7'.
    py::array origin(py::dtype("<U7"), std::vector<py::ssize_t>{G});
    auto* oc = static_cast<char32_t*>(origin.mutable_data());
    const bool with_flags = g.flags.size() == g.points.size() &&
                            std::any_of(g.flags.begin(), g.flags.end(),
                                        [](std::uint8_t f) { return (f & kPointInferred) != 0; });
    py::array_t<bool> observed({with_flags ? G : 0, py::ssize_t{4}});
    py::array_t<std::int64_t> num_inferred({with_flags ? G : 0});
    const bool with_reach = G > 0 && g.result.grasps.front().reachable.has_value();
    py::array_t<bool> reachable({with_reach ? G : 0, py::ssize_t{4}});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (py::ssize_t k = 0; k < G; ++k) {
        const PlannedGrasp& pg = g.result.grasps[static_cast<std::size_t>(k)];
        static const GraspDescription kNone;
        const GraspDescription& d = static_cast<std::size_t>(k) < g.result.descriptions.size()
                                        ? g.result.descriptions[static_cast<std::size_t>(k)]
                                        : kNone;
        int inferred = 0;
        for (int c = 0; c < 4; ++c) {
            const std::uint32_t i = pg.indices[static_cast<std::size_t>(c)];
            ip[k * 4 + c] = i;
            for (int a = 0; a < 3; ++a) {
                pos[(k * 4 + c) * 3 + a] = g.points.positions[i][a];
                nor[(k * 4 + c) * 3 + a] = g.points.normals[i][a];
                frc[(k * 4 + c) * 3 + a] = d.forces[static_cast<std::size_t>(c)][a];
            }
            if (with_flags) {
                const bool seen = (g.flags[i] & kPointInferred) == 0;
                observed.mutable_at(k, c) = seen;
                inferred += seen ? 0 : 1;
            }
            if (with_reach)
                reachable.mutable_at(k, c) = (*pg.reachable)[static_cast<std::size_t>(c)];
        }
        if (with_flags) num_inferred.mutable_at(k) = inferred;
        eps[k] = pg.epsilon;
        sc[k] = pg.score();
        hc[k] = d.concurrency.has_value();
        for (int a = 0; a < 3; ++a) con[k * 3 + a] = d.concurrency ? (*d.concurrency)[a] : nan;
        const std::string o = to_string(pg.origin);
        for (std::size_t c = 0; c < 7; ++c)
            oc[k * 7 + static_cast<py::ssize_t>(c)] = c < o.size() ? o[c] : 0;
    }
    g.indices = idx;
    g.positions = positions;
    g.normals = normals;
    g.epsilon = epsilon;
    g.score = score;
    g.forces = forces;
    g.concurrency_points = concurrency;
    g.has_concurrency_point = has_con;
    g.origin = origin;
    g.observed = with_flags ? py::object(observed) : py::none();
    g.num_inferred = with_flags ? py::object(num_inferred) : py::none();
    g.reachable = with_reach ? py::object(reachable) : py::none();
    fill_hand_arrays(g);
}

/// The grasp search of `fcgrasp grasp` on arrays: `params_json` holds `grasp:` keys.
std::shared_ptr<PyGrasps> grasp_arrays(const py::object& positions, const py::object& normals,
                                       const py::object& fields, const std::string& params_json,
                                       const py::object& progress, const std::string& hand) {
    auto g = std::make_shared<PyGrasps>();
    const auto t_in = Clock::now();
    g->params = parse_grasp_params(to_yaml(Json::parse(params_json)));
    std::shared_ptr<const hand::HandModel> hand_model;
    if (!hand.empty())
        hand_model = std::make_shared<const hand::HandModel>(
            hand::HandModel::load(hand_spec(hand, ".", "hand")));
    else if (g->params.require_hand_feasible.value_or(false))
        throw InputError("require_hand_feasible", "= true needs hand=");
    g->points.positions = read_rows3d(positions, "points", false);
    g->points.normals = read_rows3d(normals, "normals", false);
    if (g->points.normals.size() != g->points.size())
        throw InputError("normals", "has " + std::to_string(g->points.normals.size()) +
                                        " rows for " + std::to_string(g->points.size()) +
                                        " points; expected one a point");
    // Normalised in double, as the PCD reader of `fcgrasp grasp` does (a zero or non-finite
    // normal is left for the search to name).
    for (Eigen::Vector3d& n : g->points.normals) {
        const double length = n.norm();
        if (length >= 1e-6 && std::isfinite(length)) n /= length;
    }
    if (g->points.size() < 4)
        throw InputError(
            "points", "has " + std::to_string(g->points.size()) + " points; at least 4 are needed");
    std::vector<PointField> point_fields;
    if (!fields.is_none())
        for (const auto& kv : fields.cast<py::dict>()) {
            const std::string name = py::str(kv.first).cast<std::string>();
            point_fields.push_back(
                {name, read_values(kv.second, "fields['" + name + "']", g->points.size())});
        }
    g->flags = point_flags_from_fields(point_fields, g->points.size(), g->params);
    if (hand_model) {  // the hand must not penetrate the points given
        auto obstacles = std::make_shared<hand::Obstacles>();
        obstacles->add_points(g->points.positions);
        obstacles->finish();
        hand::attach_hand(g->params, hand_model, std::move(obstacles));
    }
    const double input_s = seconds_since(t_in);
    double plan_s = 0.0;
    g->result = run_released(
        [&](const std::atomic<bool>& cancel, const Emit& emit) {
            PlanParams plan = g->params;
            plan.search.cancel = &cancel;
            const auto start = Clock::now();
            plan.search.progress = [&](const SearchProgress& sp) {
                emit(progress_event(search_progress(sp, g->points.size(), seconds_since(start))));
            };
            PlanResult r = plan_grasps(g->points, plan, {}, g->flags);
            plan_s = seconds_since(start);
            return r;
        },
        progress);
    const auto t_out = Clock::now();
    fill_arrays(*g);
    g->summary = grasps_document(g->points, g->params, g->result, g->flags, false);
    g->summary.erase("grasps");
    g->timings["input_s"] = input_s;
    g->timings["plan_s"] = plan_s;
    g->timings["output_s"] = seconds_since(t_out);
    return g;
}

// ---- runs, stages, sources ----------------------------------------------------------------

struct PyRun {
    std::shared_ptr<PyCloud> cloud;
    std::shared_ptr<PyGrasps> grasps;  ///< null when the search did not run
    Json stages;
    std::string output_dir;
};

std::shared_ptr<PyRun> run_config(const std::string& input, bool is_text,
                                  const std::string& base_dir,
                                  const std::vector<std::string>& overrides,
                                  const py::object& output_dir, bool grasp, const py::object& until,
                                  const std::string& defaults_json, const py::object& progress) {
    const Json d = Json::parse(defaults_json);
    RunInput in;
    in.input = input;
    in.overrides = overrides;
    // The objects named, as `fcgrasp run --pick-pixel/--pick-point/--object-mask/--max-objects`.
    ObjectChoice objects;
    objects.pick_pixel = d.value("pick_pixel", std::string());
    objects.pick_point = d.value("pick_point", std::string());
    objects.object_mask = d.value("object_mask", std::string());
    if (d.contains("max_objects")) objects.max_objects = d["max_objects"].get<int>();
    for (std::string& a : object_choice_overrides(objects)) in.overrides.push_back(std::move(a));
    in.defaults.complete = d.value("complete", true);
    in.defaults.intrinsics = d.value("intrinsics", std::string());
    in.defaults.units = d.value("units", std::string());
    in.defaults.count = d.value("count", 1200);
    in.defaults.depth_units_per_m = d.value("depth_scale", 0.0);
    PipelineConfig config = is_text ? [&] {
        PipelineConfig c = parse_pipeline_config(input, base_dir, in.overrides, "config");
        if (!in.defaults.complete) drop_stage(c, "complete_symmetry");
        return c;
    }()
                                    : run_input_config(in);
    if (d.contains("hand")) set_hand(config, hand_spec(d["hand"].get<std::string>(), ".", "hand"));
    RunResult r = run_released(
        [&](const std::atomic<bool>& cancel, const Emit& emit) {
            RunOptions o;
            o.write_outputs = !output_dir.is_none();
            if (o.write_outputs) o.output_dir = py::str(output_dir).cast<std::string>();
            if (!until.is_none()) o.until = py::str(until).cast<std::string>();
            o.grasp = grasp;
            o.cancel = &cancel;
            o.progress = [&](const RunProgress& p) { emit(progress_event(p)); };
            return run_pipeline(config, o);
        },
        progress);
    auto out = std::make_shared<PyRun>();
    out->output_dir = r.output_dir;
    out->stages = r.stages_document;
    if (r.grasps) {
        auto g = std::make_shared<PyGrasps>();
        g->points.positions.reserve(r.cloud.size());
        for (const auto& p : r.cloud.positions) g->points.positions.push_back(p.cast<double>());
        for (const auto& n : r.cloud.normals) g->points.normals.push_back(n.cast<double>());
        if (const std::vector<float>* observed = r.cloud.field("observed")) {
            g->flags.assign(r.cloud.size(), 0);
            for (std::size_t i = 0; i < g->flags.size(); ++i)
                if ((*observed)[i] < 0.5f) g->flags[i] = kPointInferred;
        }
        g->params = config.grasp;
        g->result = std::move(*r.grasps);
        fill_arrays(*g);
        g->run_document = r.grasps_document;
        g->summary = r.grasps_document;
        g->summary.erase("grasps");
        out->grasps = g;
    }
    out->cloud = std::make_shared<PyCloud>();
    out->cloud->cloud = std::move(r.cloud);
    out->cloud->context = std::move(r.context);
    return out;
}

std::shared_ptr<PyCloud> run_stage(const std::string& name, const PyCloud& in,
                                   const std::string& params_json, const py::object& progress) {
    const std::unique_ptr<PipelineStage> stage =
        make_stage(name, to_yaml(Json::parse(params_json)));
    auto out = std::make_shared<PyCloud>();
    out->cloud = in.cloud;
    out->context = in.context;
    const StageReport report = run_released(
        [&](const std::atomic<bool>&, const Emit&) {
            StageReport rep;
            stage->run(out->cloud, out->context, rep);
            return rep;
        },
        progress);
    for (const auto& [k, v] : report.counters) out->report[k] = v;
    for (const auto& [k, v] : report.notes) out->report[k] = v;
    return out;
}

std::shared_ptr<PyCloud> load_source_json(const std::string& source_json,
                                          const std::string& base_dir) {
    // Through a one-stage-free config, so paths resolve and keys are checked as in a file.
    const Json source = Json::parse(source_json);
    const PipelineConfig config =
        parse_pipeline_config(Json{{"source", source}}.dump(), base_dir, {}, "source");
    SourceResult r = run_released(
        [&](const std::atomic<bool>&, const Emit&) { return load_source(config.source); },
        py::none());
    auto out = std::make_shared<PyCloud>();
    out->cloud = std::move(r.cloud);
    out->context.depth_images = std::move(r.depth_images);
    out->report = {{"dropped_non_finite", r.dropped_non_finite},
                   {"holes", r.holes},
                   {"dropped_degenerate_faces", r.dropped_degenerate_faces}};
    if (!r.empty_reason.empty()) out->report["empty_reason"] = r.empty_reason;
    return out;
}

std::shared_ptr<PyCloud> load_points(const std::string& path) {
    std::vector<PointField> fields;
    auto out = std::make_shared<PyCloud>();
    const SurfacePoints p = read_surface_points_pcd(path, &fields, &out->cloud.normals);
    for (const Eigen::Vector3d& x : p.positions) out->cloud.positions.push_back(x.cast<float>());
    out->cloud.normals_inward = true;
    out->cloud.fields = std::move(fields);
    return out;
}

WrenchFrame frame_of(const std::array<Eigen::Vector3d, 4>& x, const py::object& center,
                     const py::object& length) {
    SurfacePoints four;
    four.positions.assign(x.begin(), x.end());
    WrenchFrame f = WrenchFrame::of(four);
    if (!center.is_none())
        f.center =
            read_rows3d(py::module_::import("numpy").attr("reshape")(center, py::make_tuple(1, 3)),
                        "torque_center")[0];
    if (!length.is_none()) {
        f.length = length.cast<double>();
        if (!(f.length > 0) || !std::isfinite(f.length))
            throw InputError("torque_length", "= " + std::to_string(f.length) + " must be > 0");
    }
    return f;
}

std::array<Eigen::Vector3d, 4> four_rows(const py::object& a, const std::string& name) {
    const std::vector<Eigen::Vector3d> rows = read_rows3d(a, name);
    if (rows.size() != 4)
        throw InputError(name, "has " + std::to_string(rows.size()) + " rows; expected 4 contacts");
    return {rows[0], rows[1], rows[2], rows[3]};
}

std::array<Eigen::Vector3d, 4> unit_rows(const py::object& a, const std::string& name) {
    std::array<Eigen::Vector3d, 4> n = four_rows(a, name);
    for (std::size_t i = 0; i < 4; ++i) {
        if (!(n[i].norm() > 1e-9))
            throw InputError(name, "row " + std::to_string(i) + " has zero length");
        n[i].normalize();
    }
    return n;
}

void check_cone(double half_angle_deg, int cone_edges) {
    if (!(half_angle_deg > 0.0 && half_angle_deg < 90.0))
        throw InputError("half_angle_deg",
                         "= " + std::to_string(half_angle_deg) + " must be in (0, 90)");
    if (cone_edges < 3)
        throw InputError("cone_edges", "= " + std::to_string(cone_edges) + " must be >= 3");
}

/// Four contacts (positions, unit inward normals) and their torque frame, checked.
struct FourContacts {
    std::array<Eigen::Vector3d, 4> x, n;
    WrenchFrame frame;
    FourContacts(const py::object& positions, const py::object& normals, double half_angle_deg,
                 const py::object& center, const py::object& length, int cone_edges)
        : x(four_rows(positions, "positions")), n(unit_rows(normals, "normals")) {
        check_cone(half_angle_deg, cone_edges);
        frame = frame_of(x, center, length);
    }
};

py::array_t<bool> passed_array(const VerifyOutcome& v) {
    py::array_t<bool> passed({static_cast<py::ssize_t>(v.passed.size())});
    for (std::size_t i = 0; i < v.passed.size(); ++i)
        passed.mutable_at(static_cast<py::ssize_t>(i)) = v.passed[i];
    return passed;
}

py::dict stage_docs_python() {
    py::dict out;
    for (const StageDoc& s : stage_docs()) {
        Json defaults = Json::object();
        try {
            defaults = yaml_to_json(make_stage(s.name, YAML::Node())->resolved());
        } catch (const std::exception&) {
        }
        py::list params;
        for (const ParamDoc& p : s.params) {
            py::dict d;
            d["name"] = p.name;
            d["type"] = p.type;
            d["default_text"] = p.default_value;
            d["doc"] = p.doc;
            if (defaults.is_object() && defaults.contains(p.name))
                d["default"] = to_python(defaults[p.name]);
            params.append(d);
        }
        out[py::str(s.name)] = py::dict(py::arg("doc") = s.doc, py::arg("params") = params);
    }
    return out;
}

}  // namespace
}  // namespace fcgrasp::python

PYBIND11_MODULE(_fcgrasp, m) {
    using namespace fcgrasp;
    using namespace fcgrasp::python;
    m.doc() = "fcgrasp's C++ core; use the fcgrasp package, not this module";
    m.attr("__version__") = program_version();
    py::register_exception_translator(&translate);

    py::class_<PyCloud, std::shared_ptr<PyCloud>>(m, "Cloud", R"doc(
A point cloud in metres: (N, 3) float32 positions, optional unit normals, named per-point float32
fields (e.g. "observed", "orientation_confidence", "surface_variation"), the sensors that saw it,
and the pipeline context the stages that made it left (depth images, a removed support plane).
The arrays are read-only views of the C++ data; copy them to change them and build a new Cloud.)doc")
        .def(py::init(&make_cloud), py::arg("positions"), py::arg("normals") = py::none(),
             py::arg("normals_inward") = false, py::arg("fields") = py::none(),
             py::arg("viewpoint") = py::none(),
             "Cloud(positions, normals=None, normals_inward=False, fields=None, viewpoint=None): "
             "copies the arrays (float32 or float64, any layout); normals are normalised; "
             "`viewpoint` (3,) is one sensor's position (metres)")
        .def("__len__", [](const PyCloud& c) { return c.cloud.size(); })
        .def_property_readonly(
            "positions",
            [](py::object self) { return view_rows(self.cast<PyCloud&>().cloud.positions, self); },
            "(N, 3) float32, metres (read-only view)")
        .def_property_readonly(
            "normals",
            [](py::object self) -> py::object {
                const PyCloud& c = self.cast<PyCloud&>();
                if (!c.cloud.has_normals()) return py::none();
                return view_rows(c.cloud.normals, self);
            },
            "(N, 3) float32 unit normals (read-only view), or None")
        .def_property_readonly(
            "normals_inward", [](const PyCloud& c) { return c.cloud.normals_inward; },
            "True once the normals point into the object (orient_normals)")
        .def_property_readonly(
            "fields",
            [](py::object self) {
                py::dict d;
                for (const PointField& f : self.cast<PyCloud&>().cloud.fields)
                    d[py::str(f.name)] = view_values(f.values, self);
                return d;
            },
            "named per-point float32 fields, as read-only (N,) views")
        .def_property_readonly(
            "sensors", [](const PyCloud& c) { return sensors_of(c.cloud); },
            "the sensors that saw the points (pose, origin, intrinsics)")
        .def_property_readonly(
            "report", [](const PyCloud& c) { return to_python(c.report); },
            "what the stage (or source) that made this cloud reported")
        .def("__repr__", [](const PyCloud& c) {
            return "<fcgrasp.Cloud " + std::to_string(c.cloud.size()) + " points" +
                   (c.cloud.has_normals()
                        ? (c.cloud.normals_inward ? ", inward normals" : ", normals")
                        : "") +
                   ">";
        });

    py::class_<PyGrasps, std::shared_ptr<PyGrasps>>(m, "GraspResult", R"doc(
The ranked grasps of a search, best first (by score = epsilon x inferred_weight^num_inferred), as
numpy arrays, with the run's stats and parameters; to_json(path) writes the fcgrasp.grasps/1
document `fcgrasp grasp` writes.)doc")
        .def("__len__", [](const PyGrasps& g) { return g.result.grasps.size(); })
        .def_readonly("indices", &PyGrasps::indices, "(G, 4) int64 point indices, ascending")
        .def_readonly("positions", &PyGrasps::positions, "(G, 4, 3) contact positions, metres")
        .def_readonly("normals", &PyGrasps::normals, "(G, 4, 3) inward contact normals")
        .def_readonly("epsilon", &PyGrasps::epsilon, "(G,) Ferrari-Canny epsilon (L1)")
        .def_readonly("score", &PyGrasps::score, "(G,) the ranking's key")
        .def_readonly("forces", &PyGrasps::forces,
                      "(G, 4, 3) the exact test's equilibrium forces, sum of |f| = 1")
        .def_readonly("concurrency_points", &PyGrasps::concurrency_points,
                      "(G, 3) where the lines of force meet; NaN rows where they do not")
        .def_readonly("has_concurrency_point", &PyGrasps::has_concurrency_point, "(G,) bool")
        .def_readonly("origin", &PyGrasps::origin, "(G,) 'search', 'random' or 'refined'")
        .def_readonly("observed", &PyGrasps::observed,
                      "(G, 4) bool per contact on an observed point, or None without inferred "
                      "points")
        .def_readonly("num_inferred", &PyGrasps::num_inferred, "(G,) int64, or None")
        .def_readonly("reachable", &PyGrasps::reachable,
                      "(G, 4) bool per finger (runs with reachability), or None")
        .def_readonly("hand_feasible", &PyGrasps::hand_feasible,
                      "(G,) bool: the hand can make the grasp (runs with a hand), or None")
        .def_readonly("hand_fingers", &PyGrasps::hand_fingers,
                      "(G, 4) int64: per contact, the index of the tip (stats' hand tips) that "
                      "takes it, -1 where there is no configuration; or None")
        .def_readonly("hand_palm_pose", &PyGrasps::hand_palm_pose,
                      "(G, 7) the URDF root's pose [tx, ty, tz, qx, qy, qz, qw], or None")
        .def_readonly("hand_joints", &PyGrasps::hand_joints,
                      "(G, J) joint angles (radians) in the hand's joint_names order, or None")
        .def_readonly("hand_pregrasp_joints", &PyGrasps::hand_pregrasp_joints,
                      "(G, J) the pre-grasp's joint angles (every tip 2 cm back), or None")
        .def_readonly("hand_tip_error", &PyGrasps::hand_tip_error,
                      "(G,) metres from each tip's centre to its target, the largest; or None")
        .def_readonly("hand_clearance", &PyGrasps::hand_clearance,
                      "(G,) metres from the hand's links to the obstacles, the least; or None")
        .def_property_readonly(
            "stats", [](const PyGrasps& g) { return to_python(g.summary["stats"]); },
            "grasps.json's stats, as a dict")
        .def_property_readonly(
            "parameters", [](const PyGrasps& g) { return to_python(g.summary["parameters"]); },
            "grasps.json's parameters, as a dict")
        .def_property_readonly(
            "reason",
            [](const PyGrasps& g) -> py::object {
                if (!g.summary.contains("reason")) return py::none();
                return py::str(g.summary["reason"].get<std::string>());
            },
            "why there is no grasp (None when there are grasps)")
        .def_readonly("timings", &PyGrasps::timings,
                      "seconds: input_s (arrays in), plan_s (the C++ planner), output_s (arrays "
                      "out)")
        .def(
            "to_dict", [](const PyGrasps& g) { return to_python(g.document()); },
            "the whole fcgrasp.grasps/1 document as a dict")
        .def(
            "to_json",
            [](const PyGrasps& g, const std::string& path) {
                write_json_atomically(path, g.document());
            },
            py::arg("path"), "writes the fcgrasp.grasps/1 document (atomically)")
        .def("__repr__", [](const PyGrasps& g) {
            return "<fcgrasp.GraspResult " + std::to_string(g.result.grasps.size()) + " of " +
                   std::to_string(g.result.stats.num_grasps) + " grasps found>";
        });

    py::class_<PyRun, std::shared_ptr<PyRun>>(m, "RunResult",
                                              "What a pipeline run gives: the points after the "
                                              "stages, per-stage stats and the grasps")
        .def_readonly("cloud", &PyRun::cloud, "the Cloud after the last stage run")
        .def_readonly("grasps", &PyRun::grasps,
                      "a GraspResult, or None when the search did not run")
        .def_property_readonly(
            "stages", [](const PyRun& r) { return to_python(r.stages["stages"]); },
            "stages.json's per-stage records (points in/out, seconds, counters)")
        .def_property_readonly(
            "source", [](const PyRun& r) { return to_python(r.stages["source"]); },
            "stages.json's record of the source")
        .def_property_readonly("run_id",
                               [](const PyRun& r) { return r.stages.value("run_id", ""); })
        .def_property_readonly("total_seconds",
                               [](const PyRun& r) { return r.stages.value("total_seconds", 0.0); })
        .def_property_readonly(
            "output_dir",
            [](const PyRun& r) -> py::object {
                if (r.output_dir.empty()) return py::none();
                return py::str(r.output_dir);
            },
            "the output folder, or None when nothing was written");

    m.def("grasp", &grasp_arrays, py::arg("points"), py::arg("normals"), py::arg("fields"),
          py::arg("params_json"), py::arg("progress"), py::arg("hand") = std::string());
    m.def("run", &run_config, py::arg("input"), py::arg("is_text"), py::arg("base_dir"),
          py::arg("overrides"), py::arg("output_dir"), py::arg("grasp"), py::arg("until"),
          py::arg("defaults_json"), py::arg("progress"));
    m.def("run_stage", &run_stage, py::arg("name"), py::arg("cloud"), py::arg("params_json"),
          py::arg("progress"));
    m.def("load_source", &load_source_json, py::arg("source_json"), py::arg("base_dir"));
    m.def("load_points", &load_points, py::arg("path"));
    m.def("stage_docs", &stage_docs_python);
    m.def("grasp_defaults", [] {
        // (key, default) pairs in the order of config.resolved.yaml's grasp:.
        py::list pairs;
        for (const auto& kv : resolved_grasp_params(parse_grasp_params(YAML::Node())))
            pairs.append(
                py::make_tuple(kv.first.as<std::string>(), to_python(yaml_to_json(kv.second))));
        return pairs;
    });
    m.def(
        "verify",
        [](const std::string& doc_json, const std::string& subject, int cone_edges) {
            return passed_array(verify_grasps_document(Json::parse(doc_json), subject, cone_edges));
        },
        py::arg("doc_json"), py::arg("subject"), py::arg("cone_edges"));
    m.def(
        "verify_result",
        [](const PyGrasps& g, int cone_edges) {
            return passed_array(verify_grasps_document(g.document(), "grasps", cone_edges));
        },
        py::arg("result"), py::arg("cone_edges"));
    m.def(
        "verify_file",
        [](const std::string& path, int cone_edges) {
            return passed_array(verify_grasps_document(read_json(path), path, cone_edges));
        },
        py::arg("path"), py::arg("cone_edges"));
    m.def(
        "epsilon",
        [](const py::object& positions, const py::object& normals, double half_angle_deg,
           const py::object& center, const py::object& length, int cone_edges) {
            const FourContacts g(positions, normals, half_angle_deg, center, length, cone_edges);
            py::gil_scoped_release release;
            return ferrari_canny_epsilon(g.x, g.n, g.frame,
                                         QualityParams{half_angle_deg, cone_edges});
        },
        py::arg("positions"), py::arg("normals"), py::arg("half_angle_deg"),
        py::arg("torque_center"), py::arg("torque_length"), py::arg("cone_edges"));
    m.def(
        "force_closure",
        [](const py::object& positions, const py::object& normals, double half_angle_deg,
           const py::object& center, const py::object& length, int cone_edges) {
            const FourContacts g(positions, normals, half_angle_deg, center, length, cone_edges);
            ForceClosureParams p;
            p.half_angle_deg = half_angle_deg;
            p.cone_edges = cone_edges;
            const ForceClosureResult r = test_force_closure(g.x, g.n, g.frame, p);
            double* data = nullptr;
            py::array_t<double> forces = new_doubles({4, 3}, &data);
            for (int i = 0; i < 4; ++i)
                for (int a = 0; a < 3; ++a)
                    data[i * 3 + a] = r.forces[static_cast<std::size_t>(i)][a];
            return py::dict(py::arg("force_closure") = r.force_closure,
                            py::arg("margin") = r.margin, py::arg("rank") = r.rank,
                            py::arg("forces") = forces);
        },
        py::arg("positions"), py::arg("normals"), py::arg("half_angle_deg"),
        py::arg("torque_center"), py::arg("torque_length"), py::arg("cone_edges"));
}
