"""The hand from Python (issue 27): fcgrasp.grasp(..., hand=) returns the configuration arrays,
every grasp feasible, and a run with hand= writes the same document fields as the CLI."""
import numpy as np
import pytest

import fcgrasp


def sphere(n=600, radius=0.03, seed=3):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return radius * u, -u


def test_grasp_with_the_allegro_hand_gives_its_configurations():
    p, n = sphere()
    r = fcgrasp.grasp(p, n, hand="allegro_right", output_grasps=8, depth=3)
    assert len(r) == 8
    assert r.hand_feasible.dtype == bool and r.hand_feasible.all()
    assert r.hand_joints.shape == (8, 16)
    assert r.hand_pregrasp_joints.shape == (8, 16)
    assert r.hand_palm_pose.shape == (8, 7)
    np.testing.assert_allclose(np.linalg.norm(r.hand_palm_pose[:, 3:], axis=1), 1.0, atol=1e-9)
    assert r.hand_fingers.shape == (8, 4)
    for row in r.hand_fingers:  # each contact gets its own tip
        assert sorted(row.tolist()) == [0, 1, 2, 3]
    assert (r.hand_tip_error <= 1e-3).all()
    doc = r.to_dict()
    assert doc["hand"]["name"] == "allegro_right"
    assert doc["stats"]["hand"]["feasible"] >= 8
    for k, g in enumerate(doc["grasps"]):
        np.testing.assert_allclose(g["hand"]["joints"], r.hand_joints[k])


def test_without_a_hand_the_arrays_are_none():
    p, n = sphere(200)
    r = fcgrasp.grasp(p, n, output_grasps=4, depth=3)
    assert r.hand_feasible is None and r.hand_joints is None


def test_a_bad_hand_raises_naming_it():
    p, n = sphere(200)
    with pytest.raises(ValueError, match="hand: 'nope' is neither a shipped hand"):
        fcgrasp.grasp(p, n, hand="nope")
