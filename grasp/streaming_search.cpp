#include "grasp/streaming_search.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <array>
#include <cmath>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <queue>
#include <stdexcept>
#include <thread>

#include "grasp/error.hpp"
#include "grasp/search_internal.hpp"

namespace fcgrasp {
using namespace search_detail;

namespace {

/// A cell waiting in the queue: an item, with the axes crossing it.
struct Job {
    double score = 0.0;
    std::uint32_t item = 0;
    int depth = 1;              ///< its level: 1 for the top-level cells
    bool samples_only = false;  ///< a large cell's own samples, apart from its sub-cells
    Cube cube;
    std::uint64_t path = 0;
    std::vector<std::uint32_t> points;
    /// std::priority_queue keeps the largest on top: best score, then the oldest item.
    bool operator<(const Job& o) const {
        if (score != o.score) return score < o.score;
        return item > o.item;
    }
};

constexpr const char* kReasons[] = {"", "max_grasps", "grasp_limit", "time_budget", "interrupted"};

}  // namespace

struct StreamingSearch::Impl {
    SurfacePoints points;  // checked, normals renormalised where needed
    SearchParams params;
    Cube initial;
    std::uint64_t root_path = 0;
    GroupedHits top;  // the top level's partition: top.cells, its cells with >= 4 hits, by index
    /// Starts run()'s workers while the constructor partitions (see ParallelStart).
    std::unique_ptr<ParallelStart> starter;
    /// Top-level cell `index`'s job, or nothing if its axes are fewer than 4 (GroupedHits::cell).
    std::optional<Job> top_job(std::uint32_t index) {
        CellPoints cell = top.cell(index);
        if (cell.points.size() < 4) return std::nullopt;
        Job job;
        job.cube = initial.cell(index, params.subdivision);
        job.score = cell_score(points, cell.points, job.cube.center(), initial.side);
        job.item = new_item({index});
        job.path = child_path(root_path, index);
        job.points = std::move(cell.points);
        return job;
    }
    struct Item {
        std::vector<std::uint32_t> cells;  // its cell's indices from level 1 down
        bool expanded = false;             // its large sub-cells were made items of their own
        bool samples_only = false;         // only its cell's own samples
    };
    std::deque<Item> item_cells;
    std::mutex items_mutex;

    std::uint32_t new_item(std::vector<std::uint32_t> cells, bool samples_only = false) {
        std::lock_guard<std::mutex> lock(items_mutex);
        item_cells.push_back(Item{std::move(cells), false, samples_only});
        return static_cast<std::uint32_t>(item_cells.size() - 1);
    }

    /// An item's own work: its cell's samples (unless `apart` made them an item of their own) and
    /// the subtrees of its sub-cells, except, when `expand(job, children)` says so (and has made
    /// them items), those with >= kItemPoints axes. False if the run was stopped before the end.
    template <class Expand, class Apart>
    bool process(Context& ctx, Workspace& ws, Output& out, const Job& job, Expand&& expand,
                 Apart&& apart) {
        const CellPoints cell{0, job.points};
        if (job.samples_only) return sample_cell(ctx, ws, cell, job.cube, job.path, out);
        if (!spanning_cell(ctx, ws, cell) || bounded_cell(ctx, out, cell, job.cube)) return true;
        // The samples of a cell crossed by many axes are costly (their 4-sets grow with the
        // fourth power of the axes) and no better: they wait apart, after every other item.
        if (job.points.size() >= kApartPoints)
            apart(job);
        else if (!sample_cell(ctx, ws, cell, job.cube, job.path, out))
            return false;
        if (job.depth >= params.depth) return true;
        std::vector<CellPoints> children = partition(ctx, ws, job.points, job.cube);
        const bool expanded = expand(job, children);
        for (CellPoints& child : children) {
            if (expanded && child.points.size() >= kItemPoints) continue;
            const Cube sub = job.cube.cell(child.index, params.subdivision);
            const std::uint64_t sub_path = child_path(job.path, child.index);
            if (ctx.should_stop()) return false;
            if (!spanning_cell(ctx, ws, child) || bounded_cell(ctx, out, child, sub)) continue;
            if (!sample_cell(ctx, ws, child, sub, sub_path, out)) return false;
            if (!search_cube(ctx, ws, child.points, sub, job.depth + 2, sub_path, out))
                return false;
        }
        return true;
    }

    SearchParams budgeted;  // params with the time budget of the pass running
    const SetBound* set_bound = nullptr;
    std::unique_ptr<Context> context(double time_budget_s) {
        budgeted = params;
        budgeted.time_budget_s = time_budget_s;
        // Nothing waits to be merged: the grasp-limit guard of the canonical search is off.
        auto ctx = std::unique_ptr<Context>(new Context{
            points, budgeted,
            certificate_cos_half_angle(params.half_angle_deg, params.certificate_cone_edges),
            Clock::now(), std::numeric_limits<std::uint64_t>::max()});
        ctx->set_bound = set_bound;
        return ctx;
    }

    SearchStats stats_of(const Context& ctx, std::uint64_t done, std::uint64_t wanted) const {
        SearchStats st;
        st.num_points = points.size();
        st.initial_cube = initial;
        st.top_level_cells =
            std::uint64_t(params.subdivision) * params.subdivision * params.subdivision;
        st.raw_found = ctx.raw_found;
        st.cells_searched = ctx.cells_searched;
        st.cells_pruned = ctx.cells_pruned;
        st.cells_bounded = ctx.cells_bounded;
        st.samples_bounded = ctx.samples_bounded;
        st.samples_capped = ctx.samples_capped;
        st.first_grasp_s = ctx.first_grasp_ns >= 0 ? ctx.first_grasp_ns * 1e-9 : -1.0;
        st.search_s = std::chrono::duration<double>(Clock::now() - ctx.start).count();
        st.work_items = item_cells.size();
        st.work_items_done = done;
        if (done < wanted) st.stopped_early = kReasons[ctx.stop.load()];
        st.cells_completed = done == wanted ? st.top_level_cells : 0;
        return st;
    }
};

StreamingSearch::StreamingSearch(const SurfacePoints& input, const SearchParams& params)
    : impl_(std::make_unique<Impl>()) {
    SearchParams p = params;
    p.max_grasps = 0;
    std::optional<SurfacePoints> renormalised = checked_input(input, p);
    impl_->points = renormalised ? std::move(*renormalised) : input;
    impl_->params = p;
    impl_->initial = initial_cube(impl_->points, p.cube_scale);
    if (!(impl_->initial.side > 0.0))
        throw InputError("points", "all points coincide; the search needs a non-degenerate object");
    impl_->root_path = splitmix64(p.seed);
    auto ctx = impl_->context(0.0);
    TopLevelWalk walk(*ctx, impl_->initial);
    std::vector<std::uint32_t> starter_cells, own_cells;  // each thread's buffer of the walk
    impl_->starter = std::make_unique<ParallelStart>(p.threads, [&] { walk.walk(starter_cells); });
    walk.walk(own_cells);
    if (!impl_->starter->wait_prelude()) impl_->starter->wait();  // rethrows
    walk.group(impl_->top);
}

StreamingSearch::~StreamingSearch() = default;

void StreamingSearch::set_bound(const SetBound* bound) { impl_->set_bound = bound; }

SearchStats StreamingSearch::run(GraspSink& sink) {
    Impl& im = *impl_;
    const SearchParams& params = im.params;
    auto ctx_ptr = im.context(params.time_budget_s);
    Context& ctx = *ctx_ptr;
    // The workers were started by the constructor (a second run starts them again). Until they
    // run, this thread searches small top-level cells itself, as the sink's slot 0 (the workers
    // take 1 and up), so that the first grasps do not wait for them.
    if (!im.starter) im.starter = std::make_unique<ParallelStart>(params.threads);
    ParallelStart& starter = *im.starter;
    const int max_workers =
        params.threads > 0 ? params.threads
                           : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    sink.start(max_workers + 1);

    // Best first: a task per item created, each taking the best item waiting (not necessarily
    // its own). Tasks, not waiting threads, so that a worker with nothing to search helps with
    // the receiver's parallel work (its ranking) instead of sleeping.
    std::priority_queue<Job> queue;
    std::mutex queue_mutex;
    std::uint64_t done = 0;
    tbb::task_group tasks;
    std::function<void()> run_one;
    const auto enqueue = [&](Job job) {
        {
            std::lock_guard<std::mutex> lock(queue_mutex);
            queue.push(std::move(job));
        }
        tasks.run([&] { run_one(); });
    };
    // A job's large sub-cells become items while the queue holds fewer than kMaxQueuedPoints
    // axes in all; beyond that its subtree is searched depth first, so memory stays bounded.
    std::size_t queued_points = 0;
    const auto expand = [&](const Job& parent, std::vector<CellPoints>& children) {
        std::size_t points = 0;
        for (const CellPoints& c : children)
            if (c.points.size() >= kItemPoints) points += c.points.size();
        if (points == 0) return false;
        {
            std::lock_guard<std::mutex> lock(queue_mutex);
            if (queued_points + points > kMaxQueuedPoints) return false;
            queued_points += points;
        }
        std::vector<std::uint32_t> cells;
        {
            std::lock_guard<std::mutex> lock(im.items_mutex);
            im.item_cells[parent.item].expanded = true;
            cells = im.item_cells[parent.item].cells;
        }
        for (CellPoints& child : children) {
            if (child.points.size() < kItemPoints) continue;
            Job job;
            job.cube = parent.cube.cell(child.index, params.subdivision);
            job.score = cell_score(im.points, child.points, job.cube.center(), im.initial.side);
            cells.push_back(child.index);
            job.item = im.new_item(cells);
            cells.pop_back();
            job.depth = parent.depth + 1;
            job.path = child_path(parent.path, child.index);
            job.points = std::move(child.points);
            enqueue(std::move(job));
        }
        return true;
    };

    const auto apart = [&](const Job& cell) {
        Job job;
        job.cube = cell.cube;
        job.score = cell.score - 3.0;  // scores are in [-1, 1]: after every cell item
        job.samples_only = true;
        std::vector<std::uint32_t> cells;
        {
            std::lock_guard<std::mutex> lock(im.items_mutex);
            cells = im.item_cells[cell.item].cells;
        }
        job.item = im.new_item(std::move(cells), true);
        job.depth = cell.depth;
        job.path = cell.path;
        job.points = cell.points;
        {
            std::lock_guard<std::mutex> lock(queue_mutex);
            queued_points += job.points.size();
        }
        enqueue(std::move(job));
    };

    // Progress: at most every 0.5 s.
    constexpr std::int64_t kReportEveryNs = 500'000'000;
    std::int64_t next_report_ns = kReportEveryNs;
    const auto elapsed_ns = [&] {
        return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - ctx.start)
            .count();
    };
    run_one = [&] {
        Job job;
        {
            std::lock_guard<std::mutex> lock(queue_mutex);
            if (queue.empty() || ctx.should_stop()) return;
            job = std::move(const_cast<Job&>(queue.top()));
            queue.pop();
            queued_points -= job.points.size();
        }
        starter.note_running();
        const int worker = tbb::this_task_arena::current_thread_index() + 1;
        Workspace ws(ctx);
        Output out{nullptr, &sink, worker, job.item};
        const bool finished = im.process(ctx, ws, out, job, expand, apart);
        std::lock_guard<std::mutex> lock(queue_mutex);
        if (finished && ctx.stop.load() == kRunning) ++done;
        if (params.progress && elapsed_ns() >= next_report_ns) {
            next_report_ns = elapsed_ns() + kReportEveryNs;
            params.progress(
                SearchProgress{done, im.item_cells.size(), sink.distinct(), elapsed_ns() * 1e-9});
        }
    };
    im.item_cells.clear();
    // Each top-level cell is searched once: by this thread (claimed first) or as a job.
    const std::vector<std::uint32_t>& top = im.top.cells;
    std::unique_ptr<std::atomic<bool>[]> claimed(new std::atomic<bool>[top.size()]);
    for (std::size_t t = 0; t < top.size(); ++t) claimed[t] = false;
    starter.run([&](tbb::task_arena& arena) {
        if (arena.max_concurrency() > max_workers)
            throw std::logic_error("StreamingSearch: more workers than sink slots");
        arena.execute([&] {
            for (std::size_t t = 0; t < top.size(); ++t) {
                if (claimed[t].exchange(true)) continue;
                std::optional<Job> job = im.top_job(top[t]);
                if (!job) continue;
                {
                    std::lock_guard<std::mutex> lock(queue_mutex);
                    queued_points += job->points.size();
                }
                enqueue(std::move(*job));
            }
            tasks.wait();
        });
    });
    starter.guarded(
        [&] {
            // Small cells only, depth first within the item (no sub-cell becomes an item).
            const auto no_expand = [](const Job&, std::vector<CellPoints>&) { return false; };
            const auto never_apart = [](const Job&) {};  // small cells' samples are never apart
            Workspace ws(ctx);
            for (std::size_t t = 0; t < top.size() && !starter.running() && !ctx.should_stop();
                 ++t) {
                if (im.top.hits(top[t]) >= ParallelStart::kSmallCell || claimed[t].exchange(true))
                    continue;
                std::optional<Job> job = im.top_job(top[t]);
                if (!job) continue;
                Output out{nullptr, &sink, 0, job->item};
                const bool finished = im.process(ctx, ws, out, *job, no_expand, never_apart);
                std::lock_guard<std::mutex> lock(queue_mutex);
                if (finished && ctx.stop.load() == kRunning) ++done;
            }
        },
        [&] { ctx.request_stop(kInterrupted); });
    starter.wait();
    im.starter.reset();
    const std::uint64_t created = im.item_cells.size();
    SearchStats st = im.stats_of(ctx, done, created);
    if (params.progress)
        params.progress(SearchProgress{done, created, sink.distinct(), st.search_s});
    return st;
}

SearchStats StreamingSearch::revisit(const std::vector<std::uint32_t>& items, GraspSink& sink,
                                     double time_budget_s) {
    Impl& im = *impl_;
    const SearchParams& params = im.params;
    auto ctx_ptr = im.context(time_budget_s);
    Context& ctx = *ctx_ptr;
    tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
    const int workers = arena.max_concurrency();
    sink.start(workers);
    std::atomic<std::size_t> next{0};
    std::atomic<std::uint64_t> done{0};
    // As the run did: the large sub-cells of an expanded item are items of their own.
    const auto expand = [&](const Job& job, std::vector<CellPoints>&) {
        return im.item_cells[job.item].expanded;
    };
    const auto apart = [](const Job&) {};  // the samples are an item of their own
    arena.execute([&] {
        tbb::parallel_for(
            0, workers,
            [&](int worker) {
                Workspace ws(ctx);
                for (std::size_t r; !ctx.should_stop();) {
                    if ((r = next.fetch_add(1)) >= items.size()) break;
                    const std::uint32_t item = items[r];
                    if (item >= im.item_cells.size()) continue;
                    // The item's cell, from its indices: the partitions along its path.
                    const std::vector<std::uint32_t>& cells = im.item_cells[item].cells;
                    if (!std::binary_search(im.top.cells.begin(), im.top.cells.end(), cells[0]))
                        continue;
                    Job job;
                    job.item = item;
                    job.cube = im.initial.cell(cells[0], params.subdivision);
                    job.path = child_path(im.root_path, cells[0]);
                    job.points = im.top.cell(cells[0]).points;
                    bool found = true;
                    for (std::size_t l = 1; l < cells.size() && found; ++l) {
                        found = false;
                        for (CellPoints& child : partition(ctx, ws, job.points, job.cube))
                            if (child.index == cells[l]) {
                                job.points = std::move(child.points);
                                found = true;
                                break;
                            }
                        job.cube = job.cube.cell(cells[l], params.subdivision);
                        job.path = child_path(job.path, cells[l]);
                        job.depth = static_cast<int>(l) + 1;
                    }
                    if (!found) continue;
                    Output out{nullptr, &sink, worker, item};
                    job.samples_only = im.item_cells[item].samples_only;
                    if (im.process(ctx, ws, out, job, expand, apart) && ctx.stop.load() == kRunning)
                        done.fetch_add(1);
                }
            },
            tbb::simple_partitioner());
    });
    return im.stats_of(ctx, done.load(), items.size());
}

double cell_score(const SurfacePoints& points, const std::vector<std::uint32_t>& members,
                  const Eigen::Vector3d& centre, double scale) {
    // The 26 directions of a cube's faces, edges and corners, unit length.
    static const std::vector<Eigen::Vector3d> kDirections = [] {
        std::vector<Eigen::Vector3d> d;
        for (int x = -1; x <= 1; ++x)
            for (int y = -1; y <= 1; ++y)
                for (int z = -1; z <= 1; ++z)
                    if (x || y || z) d.push_back(Eigen::Vector3d(x, y, z).normalized());
        return d;
    }();
    std::array<double, 26> best;
    best.fill(-1.0);
    double arms = 0.0;
    for (const std::uint32_t s : members) {
        Eigen::Vector3d v = centre - points.positions[s];
        const double length = v.norm();
        arms += length;
        if (!(length > 0.0)) {
            v = points.normals[s];
        } else {
            v /= length;
            if (v.dot(points.normals[s]) < 0.0) v = -v;
        }
        for (std::size_t u = 0; u < kDirections.size(); ++u)
            best[u] = std::max(best[u], v.dot(kDirections[u]));
    }
    const double margin = *std::min_element(best.begin(), best.end());
    if (!(margin > 0.0) || members.empty() || !(scale > 0.0)) return margin;
    return margin * std::sqrt(arms / static_cast<double>(members.size()) / scale);
}

}  // namespace fcgrasp
