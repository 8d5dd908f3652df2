// fcgrasp render GRASPS.json -o FIG.png: the report picture of a grasp search (Figs. 8 and 9 of
// the paper) from a grasps document and the points it was planned on.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "hand/hand_view.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "report/grasps_document.hpp"
#include "report/grasps_ply.hpp"
#include "report/report.hpp"
#include "report/report_html.hpp"

namespace fcgrasp {

Command add_report_command(CLI::App& app) {
    struct Options {
        std::string grasps, output, points, ply, html;
        int ply_best = 10;
        ReportOptions report;
        bool quiet = false;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "render",
        "Draw the report picture of a grasps file (" + std::to_string(kReportWidth) + "x" +
            std::to_string(kReportHeight) +
            " PNG): (a) the points, (b) the concurrency points of all its grasps, (c) and (d) the "
            "two best grasps with contacts, friction cones and lines of force; with no grasps, "
            "the document's reason instead of (c) and (d)");
    cmd->add_option("grasps", o->grasps, "grasps file (fcgrasp.grasps/1 JSON)")->required();
    cmd->add_option("-o,--output", o->output, "output PNG");
    cmd->add_option("--html", o->html,
                    "also (or only) write the 3D page report.html: one offline file (three.js) "
                    "to turn the object, pick grasps and see contacts, cones, forces and the "
                    "hand");
    cmd->add_option("--points", o->points,
                    "PCD of the points the grasps were planned on (default: points.pcd beside "
                    "the grasps file)");
    cmd->add_option("--ply", o->ply,
                    "also write the points and the best grasps as a coloured PLY with the lines "
                    "of force as edges (MeshLab, CloudCompare)");
    cmd->add_option("--ply-best", o->ply_best, "number of grasps in the PLY, >= 0")
        ->capture_default_str();
    cmd->add_option("--tilt", o->report.tilt_deg,
                    "tilt of the view away from the smallest principal axis of the points, "
                    "towards the image's up, degrees, [-89, 89]")
        ->capture_default_str();
    cmd->add_option("--turn", o->report.turn_deg,
                    "turn of the view about the image's up, degrees, [-180, 180]")
        ->capture_default_str();
    cmd->add_flag("-q,--quiet", o->quiet, "no summary on stderr");
    return [o]() {
        namespace fs = std::filesystem;
        try {
            o->report.validate();
        } catch (const InputError& e) {
            throw InputError(e.message().find("tilt") == 0 ? "--tilt" : "--turn", e.message());
        }
        if (o->output.empty() && o->html.empty())
            throw InputError("--output", "give -o OUT.png, --html OUT.html or both");
        if (!o->output.empty() && fs::path(o->output).extension() != ".png")
            throw InputError("--output", "'" + o->output + "' must end in .png");
        if (!o->html.empty() && fs::path(o->html).extension() != ".html")
            throw InputError("--html", "'" + o->html + "' must end in .html");
        if (!o->ply.empty() && fs::path(o->ply).extension() != ".ply")
            throw InputError("--ply", "'" + o->ply + "' must end in .ply");
        if (o->ply_best < 0)
            throw InputError("--ply-best", "= " + std::to_string(o->ply_best) + " must be >= 0");
        const nlohmann::json doc = read_json(o->grasps);
        const std::string points_path =
            o->points.empty() ? (fs::path(o->grasps).parent_path() / "points.pcd").string()
                              : o->points;
        std::error_code ec;
        if (!fs::exists(points_path, ec))
            throw InputError(
                points_path,
                "missing: the points the grasps were planned on are needed (" +
                    std::string(o->points.empty() ? "fcgrasp run writes them beside grasps.json; "
                                                    "or give --points"
                                                  : "--points") +
                    ")");
        // The format first, so that a document of another kind is named before its points.
        check_grasps_document(doc, o->grasps);
        std::vector<PointField> fields;
        const SurfacePoints points = read_surface_points_pcd(points_path, &fields);
        check_grasps_points(doc, points.positions, points_path);
        // A completed view's points.pcd says which points are inferred: drawn apart.
        std::vector<std::uint8_t> inferred;
        for (const PointField& f : fields)
            if (f.name == "observed") {
                inferred.resize(points.size());
                for (std::size_t i = 0; i < points.size(); ++i) inferred[i] = f.values[i] < 0.5f;
            }
        if (!o->output.empty())
            write_report_png(o->output, points.positions, points.normals, doc, o->report, inferred);
        if (!o->html.empty()) {
            HtmlReportInput in;
            in.title = fs::path(o->grasps).parent_path().filename().string();
            if (in.title.empty()) in.title = o->grasps;
            in.document = &doc;
            in.positions = &points.positions;
            in.normals = &points.normals;
            in.inferred = inferred;
            if (doc.contains("hand") && doc["hand"].contains("urdf")) {
                // The hand from the document's URDF, drawn at each grasp's joints.
                hand::HandSpec spec;
                spec.urdf = doc["hand"]["urdf"].get<std::string>();
                spec.name = doc["hand"].value("name", "");
                for (std::size_t i = 0; i < 4; ++i)
                    spec.tips[i] = doc["hand"]["tips"].at(i).get<std::string>();
                spec.tip_radius = doc["hand"].value("tip_radius", 0.0);
                in.hand = hand::viewer_hand(hand::HandModel::load(spec), doc);
            }
            write_report_html(o->html, in);
        }
        if (!o->ply.empty())
            write_grasps_ply(o->ply, points.positions, points.normals, doc, o->ply_best);
        if (!o->quiet)
            std::cerr << "fcgrasp render: " << doc["grasps"].size() << " grasps on "
                      << points.size() << " points drawn to "
                      << (o->output.empty()
                              ? o->html
                              : o->output + (o->html.empty() ? "" : " and " + o->html))
                      << (o->ply.empty() ? "" : " and " + o->ply) << std::endl;
        return 0;
    };
}

}  // namespace fcgrasp
