"""fcgrasp: 4-fingered force-closure grasps from surface points, on numpy arrays.

The search is Niparnan & Sudsang's (friction-cone axes rasterised into a hierarchical grid), with
the exact force-closure test, the exact Ferrari-Canny epsilon and its proven ranking, and the
pipeline of `fcgrasp run` (depth images, PCD/PLY scans, meshes -> filtered points with inward
normals -> grasps).

    import numpy as np, fcgrasp
    cloud = fcgrasp.load_mesh("samples/duck.ply", units="mm", count=600)
    result = fcgrasp.grasp(cloud, output_grasps=10)
    print(result.epsilon[0], result.positions[0])      # the best grasp's 4 contacts
    run = fcgrasp.run("samples/torus.yaml")            # a whole pipeline, nothing written
    print(len(run.grasps), run.stages)

Errors: what the command line answers with exit 2 raises ValueError (FileNotFoundError for a
missing file) with the same message, exit 1 RuntimeError; Ctrl-C raises KeyboardInterrupt within
a second. The GIL is released while the C++ code runs.
"""

from __future__ import annotations

import inspect as _inspect
import json as _json
import os as _os
import sys as _sys
import types as _types

import numpy as _np

from . import _fcgrasp as _core
from ._fcgrasp import Cloud, GraspResult, RunResult

__version__: str = _core.__version__

# The grasp: keys whose values are real numbers (a default such as 2 is written as an integer).
_FLOAT_KEYS = {"half_angle_deg", "cube_scale", "min_contact_separation", "max_span",
               "finger_length", "diversity_distance", "min_orientation_confidence",
               "inferred_weight", "max_surface_variation"}

#: The `grasp:` keys of a pipeline config with their defaults (what fcgrasp.grasp() accepts),
#: in the order of config.resolved.yaml.
GRASP_DEFAULTS: dict = {k: float(v) if k in _FLOAT_KEYS else v for k, v in _core.grasp_defaults()}

__all__ = [
    "Cloud", "GraspResult", "RunResult", "GRASP_DEFAULTS", "grasp", "run", "verify", "epsilon",
    "force_closure", "load_scan", "load_mesh", "depth_to_cloud", "load_points", "load_source",
    "stages",
]


def _params_json(params: dict, what: str) -> str:
    try:
        return _json.dumps(params)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what}: a value is not a number, string, bool or list ({e})") from None


def grasp(points, normals=None, *, fields=None, progress=None, hand=None,
          **params) -> GraspResult:
    """Finds force-closure grasps of points with inward normals and ranks them (`fcgrasp grasp`).

    points: an (N, 3) array (float32 or float64, any layout; metres) or a Cloud, whose normals
        and fields are then used.
    normals: (N, 3) inward normals (unit length within 1e-3; zero or non-finite ones raise).
    fields: optional per-point arrays named as in points.pcd: "observed" (0 = inferred),
        "orientation_confidence", "surface_variation"; they drive the hand filters as in
        `fcgrasp grasp points.pcd`.
    progress: optional callable, given a dict (step, points, grasps, cells_fraction, elapsed_s,
        message) about every 0.5 s of the search.
    hand: a shipped hand's name (allegro_right) or a URDF path: only grasps it can make without
        penetrating the points are returned, with its configuration (the hand_* arrays).
    **params: the `grasp:` keys of a pipeline config, with the same defaults (GRASP_DEFAULTS),
        e.g. half_angle_deg=10, depth=4, subdivision=10, samples_per_cell=8, output_grasps=100;
        mu=... instead of half_angle_deg.
    """
    if isinstance(points, Cloud):
        if normals is not None:
            raise ValueError("normals: given twice (the Cloud has its own)")
        if points.normals is None:
            raise ValueError("points: the Cloud has no normals; estimate and orient them first")
        if fields is None:
            fields = points.fields
        points, normals = points.positions, points.normals
    if normals is None:
        raise ValueError("normals: missing; expected an (N, 3) array of inward normals")
    unknown = sorted(set(params) - set(GRASP_DEFAULTS) - {"mu"})
    if unknown:
        raise TypeError(
            f"grasp() got unexpected keyword argument(s) {', '.join(unknown)}; "
            f"the grasp keys are: {', '.join(sorted(GRASP_DEFAULTS))}, mu")
    return _core.grasp(points, normals, fields, _params_json(params, "grasp"), progress,
                       "" if hand is None else _os.fspath(hand))


def _grasp_signature():
    P = _inspect.Parameter
    ps = [P("points", P.POSITIONAL_OR_KEYWORD), P("normals", P.POSITIONAL_OR_KEYWORD, default=None),
          P("fields", P.KEYWORD_ONLY, default=None), P("progress", P.KEYWORD_ONLY, default=None)]
    ps.append(P("hand", P.KEYWORD_ONLY, default=None))
    ps += [P(k, P.KEYWORD_ONLY, default=v) for k, v in GRASP_DEFAULTS.items()]
    ps.append(P("mu", P.KEYWORD_ONLY, default=None))
    return _inspect.Signature(ps, return_annotation="GraspResult")


grasp.__signature__ = _grasp_signature()


def run(config, base_dir=None, *, output_dir=None, overrides=None, grasp=True, until=None,
        complete=True, intrinsics=None, units=None, count=1200, depth_scale=None,
        pick_pixel=None, pick_point=None, object_mask=None, max_objects=None,
        hand=None, progress=None) -> RunResult:
    """Runs a pipeline in-process (`fcgrasp run`): source -> stages -> grasp search.

    config: a path to a pipeline YAML, or to a data file (scan, mesh, depth image: its default
        pipeline, as `fcgrasp run FILE`), or a dict with the YAML's schema (source, stages, grasp,
        output). Relative paths in a dict resolve against `base_dir` (default: the working
        folder); in a file, against the file's folder.
    output_dir: write the outputs `fcgrasp run` writes there (points.pcd, grasps.json, ...);
        None (default) writes nothing.
    overrides: {"grasp.depth": 3, "stages.sample.count": 500} or ["grasp.depth=3"] (--set).
    grasp: False runs the stages only (--no-grasp); until: stop after this stage (name or index).
    complete: False drops complete_symmetry (--no-complete).
    intrinsics, units, count, depth_scale: for a data file's default pipeline (--intrinsics,
        --units, --count, --depth-scale).
    pick_pixel: (u, v), the object under that pixel; pick_point: (x, y, z), the object nearest
        that world point (metres); object_mask: a detector's label image, each non-zero value one
        object; max_objects: grasp the largest N (--pick-pixel, --pick-point, --object-mask,
        --max-objects).
    hand: a shipped hand's name (allegro_right) or a URDF path (--hand): only grasps it can make
        are written, each with its palm pose and joints (GraspResult.hand_*).
    progress: optional callable given a dict per step and about every 0.5 s of the search.
    """
    if isinstance(overrides, dict):
        overrides = [f"{k}={_json.dumps(v)}" for k, v in overrides.items()]
    overrides = list(overrides or [])
    defaults = {"complete": bool(complete), "count": int(count)}
    if intrinsics is not None:
        defaults["intrinsics"] = _os.fspath(intrinsics)
    if units is not None:
        defaults["units"] = str(units)
    if depth_scale is not None:
        defaults["depth_scale"] = float(depth_scale)
    if pick_pixel is not None:
        defaults["pick_pixel"] = ",".join(str(int(c)) for c in pick_pixel)
    if pick_point is not None:
        defaults["pick_point"] = ",".join(repr(float(c)) for c in pick_point)
    if object_mask is not None:
        defaults["object_mask"] = _os.fspath(object_mask)
    if max_objects is not None:
        defaults["max_objects"] = int(max_objects)
    if hand is not None:
        defaults["hand"] = _os.fspath(hand)
    out = None if output_dir is None else _os.fspath(output_dir)
    until = None if until is None else str(until)
    if isinstance(config, dict):
        base = _os.fspath(base_dir) if base_dir is not None else _os.getcwd()
        text = _params_json(config, "config")
        return _core.run(text, True, base, overrides, out, bool(grasp), until,
                         _json.dumps(defaults), progress)
    if base_dir is not None:
        raise ValueError("base_dir: only for a dict config (a file's paths resolve against "
                         "its own folder)")
    return _core.run(_os.fspath(config), False, "", overrides, out, bool(grasp), until,
                     _json.dumps(defaults), progress)


def verify(grasps, cone_edges=None):
    """Re-checks every grasp with the exact force-closure test (`fcgrasp verify`).

    grasps: a GraspResult, a fcgrasp.grasps/1 document (dict) or the path of one. The cone model
    is the document's parameters.cone_edges unless `cone_edges` (>= 16) is given. Returns a
    (G,) bool array, True where the grasp is force closure.
    """
    edges = int(cone_edges or 0)
    if isinstance(grasps, GraspResult):  # its document in C++, without a trip through Python
        return _core.verify_result(grasps, edges)
    if isinstance(grasps, dict):
        return _core.verify(_json.dumps(grasps), "grasps", edges)
    return _core.verify_file(_os.fspath(grasps), edges)


def epsilon(positions, normals, half_angle_deg=10.0, torque_center=None, torque_length=None,
            cone_edges=16) -> float:
    """The Ferrari-Canny epsilon (L1) of 4 contacts: positions and inward normals, (4, 3).

    Torques are taken about torque_center and divided by torque_length; by default the 4
    contacts' centroid and their largest distance from it. A GraspResult's epsilon uses the
    whole object's (its parameters' torque_reference: `result.to_dict()["torque_reference"]`).
    0 when the grasp is not force closure.
    """
    return _core.epsilon(positions, normals, float(half_angle_deg), torque_center,
                         torque_length, int(cone_edges))


def force_closure(positions, normals, half_angle_deg=10.0, torque_center=None,
                  torque_length=None, cone_edges=16) -> dict:
    """The exact force-closure test of 4 contacts: {force_closure, margin, rank, forces (4, 3)}."""
    return _core.force_closure(positions, normals, float(half_angle_deg), torque_center,
                               torque_length, int(cone_edges))


def load_source(source: dict, base_dir=None) -> Cloud:
    """Reads a `source:` map of a pipeline config (type pcd, ply, mesh, depth or torus)."""
    base = _os.fspath(base_dir) if base_dir is not None else _os.getcwd()
    return _core.load_source(_params_json(source, "source"), base)


def _path_source(kind, path, **keys):
    src = {"type": kind, "path": _os.fspath(path)}
    src.update({k: v for k, v in keys.items() if v is not None})
    return load_source(src)


def load_scan(path, *, units=None, pose=None, viewpoint=None) -> Cloud:
    """A scan (.pcd or a .ply point set): units "mm" scales to metres; pose [x y z qx qy qz qw]
    puts it in the world; viewpoint [x y z] overrides the file's VIEWPOINT."""
    kind = "ply" if _os.fspath(path).lower().endswith(".ply") else "pcd"
    return _path_source(kind, path, units=units, pose=pose, viewpoint=viewpoint)


def load_mesh(path, *, count=1200, seed=1, units=None) -> Cloud:
    """A mesh (OBJ, STL, PLY with faces) sampled by area to `count` points, with inward normals
    from its winding."""
    return _path_source("mesh", path, count=count, seed=seed, units=units)


def depth_to_cloud(path, intrinsics, *, depth_scale=0.001, mask=None, pose=None) -> Cloud:
    """A depth image back-projected: intrinsics is a dict {fx, fy, cx, cy} or a file (ROS
    CameraInfo, BOP camera.json, Open3D JSON); depth_scale is metres per unit."""
    src = {"type": "depth", "depth": _os.fspath(path), "depth_scale": depth_scale}
    src["intrinsics"] = intrinsics if isinstance(intrinsics, dict) else _os.fspath(intrinsics)
    if mask is not None:
        src["mask"] = _os.fspath(mask)
    if pose is not None:
        src["pose"] = list(pose)
    return load_source(src)


def load_points(path) -> Cloud:
    """The points of `fcgrasp grasp`: a PCD with x y z normal_x normal_y normal_z (inward) and
    the fields fcgrasp run writes (observed, orientation_confidence, surface_variation)."""
    return _core.load_points(_os.fspath(path))


# ---- stages: one function per registered stage, built from the registry ----------------------

_STAGE_DOCS = _core.stage_docs()
stages = _types.ModuleType("fcgrasp.stages", "The pipeline's stages, one function each: "
                           "stage(cloud, **params) -> Cloud (the stage's report in .report).")


def _make_stage(name, doc):
    def stage(cloud, progress=None, **params):
        if not isinstance(cloud, Cloud):
            raise TypeError(f"{name}: cloud must be a fcgrasp.Cloud, got {type(cloud).__name__}")
        return _core.run_stage(name, cloud, _params_json(params, name), progress)

    P = _inspect.Parameter
    ps = [P("cloud", P.POSITIONAL_ONLY)]
    lines = [doc["doc"], "", "Parameters (as in a config's stages):"]
    for p in doc["params"]:
        default = p.get("default", p["default_text"])
        if p["type"] == "number" and isinstance(default, int) and not isinstance(default, bool):
            default = float(default)
        ps.append(P(p["name"], P.KEYWORD_ONLY, default=default))
        lines.append(f"    {p['name']} ({p['type']}, default {p['default_text']}): {p['doc']}")
    ps.append(P("progress", P.KEYWORD_ONLY, default=None))
    stage.__name__ = stage.__qualname__ = name
    stage.__module__ = "fcgrasp.stages"
    stage.__doc__ = "\n".join(lines)
    stage.__signature__ = _inspect.Signature(ps, return_annotation="Cloud")
    return stage


for _name, _doc in _STAGE_DOCS.items():
    setattr(stages, _name, _make_stage(_name, _doc))
stages.__all__ = list(_STAGE_DOCS)
_sys.modules["fcgrasp.stages"] = stages
del _name, _doc
