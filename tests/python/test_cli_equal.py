"""The module gives what the command line gives for the same input and seed: grasps, counts
and epsilon, run ids, timings and provenance aside."""
import numpy as np
import pytest

import fcgrasp
from conftest import load_json, strip_volatile

SMALL = {"depth": 3, "output_grasps": 20}


def test_grasp_equals_fcgrasp_grasp(torus_pcd, tmp_path, run_cli):
    out = tmp_path / "cli.json"
    r = run_cli("grasp", torus_pcd, "-o", out, "--depth", 3, "--output-grasps", 20, "-q")
    assert r.returncode == 0, r.stderr
    cli_doc = load_json(out)
    got = fcgrasp.grasp(fcgrasp.load_points(torus_pcd), **SMALL)
    got.to_json(str(tmp_path / "py.json"))
    py_doc = load_json(tmp_path / "py.json")
    assert len(cli_doc["grasps"]) == 20
    # The command line's defaults are the config's except time_budget_s (auto there, none here),
    # which means no budget at 300 points: the parameters differ only in that flag.
    assert py_doc["parameters"].pop("time_budget_auto") is True
    assert cli_doc["parameters"].pop("time_budget_auto") is False
    assert strip_volatile(py_doc) == strip_volatile(cli_doc)
    # The arrays say what the document says.
    np.testing.assert_array_equal(got.indices, [g["indices"] for g in cli_doc["grasps"]])
    np.testing.assert_array_equal(got.epsilon, [g["epsilon"] for g in cli_doc["grasps"]])
    np.testing.assert_array_equal(got.positions, [g["positions"] for g in cli_doc["grasps"]])
    assert list(got.origin) == [g["origin"] for g in cli_doc["grasps"]]
    assert got.stats["num_grasps"] == cli_doc["stats"]["num_grasps"]
    assert got.parameters["depth"] == 3


@pytest.mark.parametrize("config,overrides", [
    ("samples/torus.yaml", ["source.count=300", "grasp.depth=3", "grasp.output_grasps=20"]),
    ("samples/milk_carton.yaml", ["grasp.depth=3", "grasp.output_grasps=20",
                                  "stages.sample.count=300"]),
])
def test_run_equals_fcgrasp_run(config, overrides, source_dir, tmp_path, run_cli):
    cfg = source_dir / config
    args = [a for o in overrides for a in ("--set", o)]
    r = run_cli("run", cfg, "-o", tmp_path / "cli", "-q", *args)
    assert r.returncode == 0, r.stderr
    cli_doc = load_json(tmp_path / "cli" / "grasps.json")
    cli_stages = load_json(tmp_path / "cli" / "stages.json")
    res = fcgrasp.run(cfg, overrides=overrides)
    assert res.output_dir is None
    assert res.grasps is not None and len(res.grasps) == len(cli_doc["grasps"]) > 0
    assert strip_volatile(res.grasps.to_dict()) == strip_volatile(cli_doc)
    assert strip_volatile(res.stages) == strip_volatile(cli_stages["stages"])
    assert len(res.cloud) == cli_doc["stats"]["num_points"]
    np.testing.assert_array_equal(res.grasps.epsilon, [g["epsilon"] for g in cli_doc["grasps"]])


def test_run_writes_the_cli_outputs_only_when_asked(source_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = {"source": {"type": "torus", "major_radius": 0.1, "minor_radius": 0.05, "count": 300},
           "grasp": {"depth": 3, "output_grasps": 10},
           "output": {"dir": "configured_out"}}
    res = fcgrasp.run(cfg)
    assert res.output_dir is None and not (tmp_path / "configured_out").exists()
    assert len(res.grasps) == 10
    res2 = fcgrasp.run(cfg, output_dir=tmp_path / "out")
    files = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"grasps.json", "stages.json", "points.pcd", "config.resolved.yaml",
            "report.png", "grasps.ply"} <= files
    doc = load_json(tmp_path / "out" / "grasps.json")
    assert doc["run_id"] == res2.run_id
    np.testing.assert_array_equal(res.grasps.epsilon, res2.grasps.epsilon)


def test_dict_config_paths_resolve_against_base_dir(source_dir, tmp_path):
    cfg = {"source": {"type": "mesh", "path": "duck.ply", "units": "mm", "count": 300},
           "grasp": {"depth": 3, "output_grasps": 5}}
    res = fcgrasp.run(cfg, base_dir=source_dir / "samples")
    assert len(res.cloud) == 300 and len(res.grasps) == 5
    with pytest.raises(FileNotFoundError, match="duck.ply"):
        fcgrasp.run(cfg, base_dir=tmp_path)


def test_run_of_a_data_file_uses_the_default_pipeline(source_dir):
    res = fcgrasp.run(source_dir / "samples" / "duck.ply", count=300,
                      overrides={"grasp.depth": 3, "grasp.output_grasps": 5})
    assert len(res.cloud) == 300 and len(res.grasps) == 5
    stages_only = fcgrasp.run(source_dir / "samples" / "duck.ply", count=300, grasp=False)
    assert stages_only.grasps is None and len(stages_only.cloud) == 300
