"""Arrays in and out: dtypes, layouts, views, and every malformed array raising ValueError."""
import numpy as np
import pytest

import fcgrasp


def ellipsoid(n=200, seed=1, axes=(0.05, 0.035, 0.025)):
    """Points on an ellipsoid with exact inward normals (not a sphere, whose normals all meet
    at its centre and make every spanning 4-set a grasp)."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    a = np.asarray(axes)
    p = u * a
    g = p / a**2
    return p, -g / np.linalg.norm(g, axis=1, keepdims=True)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F"])
def test_cloud_round_trip(dtype, order):
    p, n = ellipsoid()
    cloud = fcgrasp.Cloud(np.asarray(p, dtype=dtype, order=order),
                          np.asarray(n, dtype=dtype, order=order), normals_inward=True,
                          fields={"observed": np.ones(len(p))})
    assert len(cloud) == len(p)
    assert cloud.positions.dtype == np.float32 and cloud.positions.shape == (len(p), 3)
    np.testing.assert_array_equal(cloud.positions, p.astype(np.float32))
    np.testing.assert_allclose(cloud.normals, n, atol=1e-6)
    assert cloud.normals_inward
    np.testing.assert_array_equal(cloud.fields["observed"], np.ones(len(p), np.float32))


def test_views_are_read_only_and_share_memory():
    p, n = ellipsoid()
    cloud = fcgrasp.Cloud(p, n)
    a, b = cloud.positions, cloud.positions
    assert not a.flags.writeable
    assert np.shares_memory(a, b)  # both views of the same C++ array: no copy per access
    with pytest.raises(ValueError):
        a[0, 0] = 1.0


def test_strided_and_integer_input():
    p, n = ellipsoid(100)
    wide = np.zeros((100, 6))
    wide[:, :3] = p
    strided = wide[:, :3]  # not contiguous
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(fcgrasp.Cloud(strided).positions, p.astype(np.float32))
    ints = np.arange(30, dtype=np.int32).reshape(10, 3)
    np.testing.assert_array_equal(fcgrasp.Cloud(ints).positions, ints.astype(np.float32))
    reversed_rows = p[::-1]
    np.testing.assert_array_equal(fcgrasp.Cloud(reversed_rows).positions,
                                  reversed_rows.astype(np.float32))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F"])
def test_grasp_accepts_dtypes_and_layouts_with_one_answer(dtype, order):
    p, n = ellipsoid(120)
    ref = fcgrasp.grasp(p, n, depth=2, output_grasps=5, refine=False)
    got = fcgrasp.grasp(np.asarray(p, dtype, order=order), np.asarray(n, dtype, order=order),
                        depth=2, output_grasps=5, refine=False)
    if dtype == np.float64:
        np.testing.assert_array_equal(got.indices, ref.indices)
        np.testing.assert_array_equal(got.epsilon, ref.epsilon)
    assert got.indices.shape[1] == 4 and got.positions.shape[1:] == (4, 3)


def test_result_arrays_match_the_points():
    p, n = ellipsoid(150)
    r = fcgrasp.grasp(p, n, depth=2, output_grasps=10)
    assert len(r) == r.indices.shape[0] == r.epsilon.shape[0] > 0
    np.testing.assert_array_equal(r.positions, p[r.indices])
    np.testing.assert_allclose(r.normals, n[r.indices], rtol=0, atol=1e-15)  # renormalised
    assert np.all(np.diff(r.score) <= 0)  # best first
    assert np.all(r.epsilon > 0)
    assert set(r.origin) <= {"search", "random", "refined"}
    np.testing.assert_allclose(np.linalg.norm(r.forces, axis=2).sum(axis=1), 1, rtol=1e-9)
    assert np.array_equal(np.isnan(r.concurrency_points).any(axis=1), ~r.has_concurrency_point)
    assert r.observed is None and r.num_inferred is None


@pytest.mark.parametrize("points,normals,text", [
    (np.zeros((10, 2)), np.zeros((10, 2)), "points: has shape (10, 2); expected (N, 3)"),
    (np.zeros((10, 3, 1)), np.zeros((10, 3)), "expected (N, 3)"),
    (np.ones((10, 3), dtype=bool), np.ones((10, 3)), "has dtype bool"),
    (np.ones((10, 3), dtype=complex), np.ones((10, 3)), "has dtype complex128"),
    (np.array([["a", "b", "c"]] * 5), np.ones((5, 3)), "has dtype <U1"),
    (np.ones((3, 3)), np.ones((3, 3)), "points: has 3 points; at least 4 are needed"),
    (np.ones((10, 3)), np.ones((9, 3)), "normals: has 9 rows for 10 points"),
])
def test_malformed_arrays_raise_value_error(points, normals, text):
    with pytest.raises(ValueError) as e:
        fcgrasp.grasp(points, normals)
    assert text in str(e.value)


def test_non_finite_and_zero_normals_raise_value_error():
    p, n = ellipsoid(50)
    bad = p.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="point 7"):
        fcgrasp.grasp(bad, n)
    zero = n.copy()
    zero[3] = 0
    with pytest.raises(ValueError, match="point 3"):
        fcgrasp.grasp(p, zero)
    with pytest.raises(ValueError, match="normals: row 3 has zero length"):
        fcgrasp.Cloud(p, zero)
    with pytest.raises(ValueError, match="positions: row 7 has a non-finite value"):
        fcgrasp.Cloud(bad)
    with pytest.raises(ValueError, match="normals"):
        fcgrasp.grasp(p, None)


def test_bad_grasp_keys():
    p, n = ellipsoid(50)
    with pytest.raises(ValueError, match="half_angle_deg"):
        fcgrasp.grasp(p, n, half_angle_deg=95)
    with pytest.raises(ValueError, match="grasp.depth"):
        fcgrasp.grasp(p, n, depth="deep")
    with pytest.raises(TypeError, match="unexpected keyword argument"):
        fcgrasp.grasp(p, n, dpeth=3)
    with pytest.raises(ValueError, match="give half_angle_deg or mu, not both"):
        fcgrasp.grasp(p, n, half_angle_deg=10, mu=0.3)


def test_fields_must_have_one_value_a_point():
    p, n = ellipsoid(50)
    with pytest.raises(ValueError, match=r"fields\['observed'\]: has shape \(49,\)"):
        fcgrasp.grasp(p, n, fields={"observed": np.ones(49)})
