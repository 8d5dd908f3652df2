"""The stages one by one over Cloud values, mixed with the user's own numpy code, give what the
same stages give in a run."""
import numpy as np
import pytest

import fcgrasp

MILK = "samples/pcl_scans/milk.pcd"


def test_stages_chain_like_a_run(source_dir):
    # The stages of samples/milk_carton.yaml (the scan's pose puts its sensor at the origin).
    stages = [("voxel_downsample", {"leaf_size": 0.004}),
              ("statistical_outlier_removal", {"k": 16, "std_mul": 2.0}),
              ("estimate_normals", {"k": 16}), ("orient_normals", {"method": "viewpoint"}),
              ("complete_symmetry", {}), ("sample", {"count": 300})]
    cloud = fcgrasp.load_scan(source_dir / MILK, pose=[0, 0, 0, 0, 0, 0, 1])
    for name, params in stages:
        cloud = getattr(fcgrasp.stages, name)(cloud, **params)
        assert "points_in" not in cloud.report  # the stage's own counters
    assert cloud.normals_inward
    res = fcgrasp.run({"source": {"type": "pcd", "path": MILK, "pose": [0, 0, 0, 0, 0, 0, 1]},
                       "stages": [{n: p} for n, p in stages]},
                      base_dir=source_dir, grasp=False)
    np.testing.assert_array_equal(cloud.positions, res.cloud.positions)
    np.testing.assert_array_equal(cloud.normals, res.cloud.normals)
    assert set(cloud.fields) == set(res.cloud.fields)
    for name in cloud.fields:
        np.testing.assert_array_equal(cloud.fields[name], res.cloud.fields[name])
    assert "observed" in cloud.fields and cloud.fields["observed"].min() == 0  # completed
    # The search takes the completed cloud's fields as `fcgrasp grasp points.pcd` does.
    g = fcgrasp.grasp(cloud, output_grasps=5)
    assert len(g) > 0, g.reason
    assert g.observed is not None and (g.num_inferred < 4).all()


def test_own_numpy_code_between_stages(source_dir):
    duck = fcgrasp.load_mesh(source_dir / "samples" / "duck.ply", units="mm", count=400)
    # A user's own step: drop the lower half, then normals from the stages again.
    p = duck.positions
    keep = p[:, 2] > np.median(p[:, 2])
    half = fcgrasp.Cloud(p[keep])
    assert half.normals is None and len(half) == keep.sum()
    with_normals = fcgrasp.stages.estimate_normals(half, k=12)
    assert with_normals.normals is not None and not with_normals.normals_inward
    assert "surface_variation" in with_normals.fields
    assert len(half) == keep.sum()  # the input is a value: unchanged


def test_stage_errors_name_the_stage_and_key():
    c = fcgrasp.Cloud(np.random.default_rng(1).normal(size=(50, 3)))
    with pytest.raises(ValueError, match="voxel_downsample: leaf_size = -1 must be > 0"):
        fcgrasp.stages.voxel_downsample(c, leaf_size=-1)
    with pytest.raises(ValueError, match="unknown key"):
        fcgrasp.stages.voxel_downsample(c, leaf=0.01)
    with pytest.raises(ValueError, match="orient_normals"):
        fcgrasp.stages.orient_normals(c)  # no normals to orient
    with pytest.raises(TypeError):
        fcgrasp.stages.sample(np.zeros((5, 3)))


def test_every_registered_stage_is_a_function_with_its_parameters():
    import inspect
    for name, doc in fcgrasp._STAGE_DOCS.items():
        f = getattr(fcgrasp.stages, name)
        params = list(inspect.signature(f).parameters)
        assert params[0] == "cloud" and params[-1] == "progress"
        assert params[1:-1] == [p["name"] for p in doc["params"]]
        assert doc["doc"] in f.__doc__
