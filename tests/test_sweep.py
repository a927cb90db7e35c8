"""Tests of galerkin_rod.sweep: executors agree, errors are recorded, grids are validated."""
import concurrent.futures as cf
import io
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from galerkin_rod.analytic import sigma_c
from galerkin_rod.params import CANONICAL, Params
from galerkin_rod.pitchfork import beta2 as beta2_vectorised
from galerkin_rod.sweep import (BRANCH_SUMMARY_FIELDS, FIRST_CREASE, BranchSummary, SweepResult,
                                TextProgress, beta2_of, branch_summary_of, sigma_c_of, sweep)

GRID = {"eps": np.array([0.02, 0.1, 0.3]), "alpha": np.array([0.0, 0.5, 1.0]),
        "gamma": np.array([0.0, 0.5, 5.0, 20.0])}


def _square_vector(p):
    """A module-level (picklable) function with an array result of shape (2,)."""
    return np.array([p.eps, p.gamma ** 2])


def _ragged(p):
    return np.zeros(2 if p.gamma < 1 else 3)


@pytest.fixture(scope="module")
def serial_beta2():
    return sweep(beta2_of, GRID)


def test_shape_coords_and_values_match_vectorised_closed_forms():
    r = sweep(sigma_c_of, GRID)
    assert r.dims == ("eps", "alpha", "gamma")
    assert r.values.shape == (3, 3, 4) and r.result_shape == ()
    E, A, G = np.meshgrid(GRID["eps"], GRID["alpha"], GRID["gamma"], indexing="ij")
    np.testing.assert_allclose(r.values, sigma_c(E, A, G), rtol=1e-14)   # inf at gamma = 0
    assert not r.errors and r.ok.all()
    for name in GRID:
        np.testing.assert_array_equal(r.coords[name], GRID[name])
    assert round(r.sel(eps=0.1, alpha=1.0, gamma=5.0), 4) == round(float(sigma_c(0.1, 1.0, 5.0)), 4)


def test_sel_and_fixed_scalars():
    r = sweep(sigma_c_of, {"eps": [0.05, 0.1], "alpha": 0.2, "gamma": np.linspace(1.0, 5.0, 3)})
    assert r.dims == ("eps", "gamma") and r.fixed == {"alpha": 0.2}
    assert round(r.sel(eps=0.1, gamma=5.0), 4) == 0.2707                  # Table 1
    np.testing.assert_array_equal(r.sel(eps=0.05), r.values[0])
    np.testing.assert_array_equal(r.sel(alpha=0.2), r.values)
    assert r.sel(eps=0.11, gamma=4.9, method="nearest") == r.values[1, 2]
    assert r.params_at((1, 2)) == CANONICAL
    with pytest.raises(ValueError, match="eps = 0.11 is not on the grid"):
        r.sel(eps=0.11)
    with pytest.raises(ValueError, match="alpha = 0.3 is not the fixed value"):
        r.sel(alpha=0.3)
    with pytest.raises(ValueError, match="'sigma' is not a parameter"):
        r.sel(sigma=0.1)


def test_array_results():
    r = sweep(_square_vector, {"eps": [0.1, 0.2], "alpha": [0.5], "gamma": [1.0, 2.0, 3.0]})
    assert r.values.shape == (2, 1, 3, 2) and r.result_shape == (2,)
    np.testing.assert_array_equal(r.values[1, 0, 2], [0.2, 9.0])


def test_errors_recorded_with_messages_and_nan(serial_beta2):
    r = serial_beta2
    assert np.isnan(r.values[:, :, 0]).all() and np.isfinite(r.values[:, :, 1:]).all()
    assert len(r.errors) == 9 and not r.ok[:, :, 0].any() and r.ok[:, :, 1:].all()
    for e in r.errors:
        assert e.index[2] == 0 and e.params.gamma == 0.0
        assert e.message.startswith("ValueError: gamma = 0.0 is outside the allowed range")
    assert [e.index for e in r.errors] == sorted(e.index for e in r.errors)


def test_inconsistent_result_shapes_are_errors():
    r = sweep(_ragged, {"eps": 0.1, "alpha": 0.2, "gamma": [0.5, 2.0, 0.7]})
    assert r.result_shape == (2,)
    assert [e.index for e in r.errors] == [(1,)] and "shape (3,)" in r.errors[0].message
    assert np.isnan(r.values[1]).all() and (r.values[[0, 2]] == 0).all()


def test_non_numeric_result_is_an_error():
    r = sweep(lambda p: "crease", {"eps": 0.1, "alpha": 0.2, "gamma": [1.0]})
    assert len(r.errors) == 1 and r.errors[0].message.startswith("TypeError")


@pytest.mark.parametrize("grid, match", [
    ({"eps": [0.1], "alpha": [0.2]}, "missing 'gamma'.*allowed names.*eps, alpha, gamma"),
    ({"eps": 0.1, "alpha": 0.2, "gamma": 1.0, "sigma": 0.1}, "unknown 'sigma'.*allowed names"),
    ({"eps": [0.1, -0.1], "alpha": 0.2, "gamma": 1.0}, r"grid\['eps'\]\[1\]: eps = -0.1 is outside"),
    ({"eps": 0.1, "alpha": [0.2, 1.5], "gamma": 1.0}, r"alpha = 1.5 is outside .*\[0, 1\]"),
    ({"eps": 0.1, "alpha": 0.2, "gamma": np.nan}, r"grid\['gamma'\]: gamma = nan"),
    ({"eps": 0.1, "alpha": 0.2, "gamma": [[1.0, 2.0]]}, r"grid\['gamma'\] has shape \(1, 2\)"),
    ({"eps": [], "alpha": 0.2, "gamma": 1.0}, r"grid\['eps'\] is empty"),
    ({"eps": "thin", "alpha": 0.2, "gamma": 1.0}, r"grid\['eps'\] = 'thin' is not a number"),
])
def test_bad_grids_raise_naming_the_parameter(grid, match):
    with pytest.raises(ValueError, match=match):
        sweep(sigma_c_of, grid)


def test_bad_arguments():
    g = {"eps": 0.1, "alpha": 0.2, "gamma": [1.0]}
    with pytest.raises(ValueError, match="chunksize = 0"):
        with cf.ThreadPoolExecutor(1) as ex:
            sweep(sigma_c_of, g, executor=ex, chunksize=0)
    with pytest.raises(ValueError, match="has no submit"):
        sweep(sigma_c_of, g, executor=object())
    with pytest.raises(ValueError, match="progress"):
        sweep(sigma_c_of, g, progress="yes")
    with pytest.raises(ValueError, match="not callable"):
        sweep(3.0, g)


@pytest.mark.parametrize("chunksize", [None, 1, 5, 100])
def test_thread_and_process_executors_give_identical_arrays(serial_beta2, chunksize):
    with cf.ThreadPoolExecutor(2) as ex:
        threads = sweep(beta2_of, GRID, executor=ex, chunksize=chunksize)
    with cf.ProcessPoolExecutor(2) as ex:
        procs = sweep(beta2_of, GRID, executor=ex, chunksize=chunksize)
    for r in (threads, procs):
        np.testing.assert_array_equal(r.values, serial_beta2.values)
        assert [(e.index, e.message) for e in r.errors] == \
               [(e.index, e.message) for e in serial_beta2.errors]


def test_process_executor_rejects_unpicklable_function():
    with cf.ProcessPoolExecutor(1) as ex:
        with pytest.raises(TypeError, match="cannot be pickled.*module-level"):
            sweep(lambda p: p.eps, {"eps": 0.1, "alpha": 0.2, "gamma": [1.0]}, executor=ex)


def test_progress_callable_and_text_bar():
    calls = []
    with cf.ThreadPoolExecutor(2) as ex:
        sweep(sigma_c_of, GRID, executor=ex, chunksize=7, progress=lambda d, t: calls.append((d, t)))
    assert calls[0] == (0, 36) and calls[-1] == (36, 36)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and len(calls) == 1 + math.ceil(36 / 7)
    buf = io.StringIO()
    sweep(sigma_c_of, GRID, progress=TextProgress(stream=buf, interval=0.0))
    lines = buf.getvalue().split("\r")
    assert "36/36 (100%)" in lines[-1] and lines[-1].endswith("\n")


def test_branch_summary_matches_the_first_integral_crease():
    """Canonical branch: the crease (first integrals: eta = 0.0493791138086) comes before
    the continuum ellipticity limit (validation: eta = 0.1165927, sigma = 0.2454481)."""
    r = sweep(branch_summary_of, {"eps": 0.1, "alpha": 0.2, "gamma": [5.0]})
    row = dict(zip(BRANCH_SUMMARY_FIELDS, r.values[0]))
    assert row["first"] == FIRST_CREASE and row["completed"] == 1.0 and row["located"] == 1.0
    assert abs(row["eta_crease"] - 0.0493791138086) < 1e-8
    assert abs(row["sigma_crease"] - 0.2665310956264) < 1e-8
    assert abs(row["eta_ellipticity"] - 0.1165927) < 3e-6
    assert abs(row["sigma_ellipticity"] - 0.2454481) < 3e-6
    assert row["sigma_ellipticity"] < row["sigma_crease"] < float(sigma_c(0.1, 0.2, 5.0))


def test_branch_summary_outside_sigma_bounds_is_an_error():
    big = Params(0.3, 1.0, 20.0)
    assert sigma_c_of(big) > 0.5
    r = sweep(BranchSummary(8, branch_kwargs={"sigma_bounds": (-0.5, 0.5)}),
              {"eps": 0.3, "alpha": 1.0, "gamma": [20.0]})
    assert r.errors and "outside sigma_bounds" in r.errors[0].message
    assert np.isnan(r.values).all()


def test_to_json_dict_maps_nan_to_none(serial_beta2):
    d = serial_beta2.to_json_dict()
    assert d["dims"] == ["eps", "alpha", "gamma"] and d["values"][0][0][0] is None
    assert d["values"][1][0][3] == serial_beta2.values[1, 0, 3]
    assert len(d["errors"]) == 9 and d["errors"][0]["params"]["gamma"] == 0.0


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(0.02, 0.3), min_size=1, max_size=4),
       st.lists(st.floats(0.0, 1.0), min_size=1, max_size=3),
       st.lists(st.floats(0.3, 20.0), min_size=1, max_size=4),
       st.integers(1, 10))
def test_property_any_chunking_matches_vectorised_beta2(eps, alpha, gamma, chunksize):
    with cf.ThreadPoolExecutor(2) as ex:
        r = sweep(beta2_of, {"eps": eps, "alpha": alpha, "gamma": gamma}, executor=ex,
                  chunksize=chunksize)
    E, A, G = np.meshgrid(eps, alpha, gamma, indexing="ij")
    np.testing.assert_allclose(r.values, beta2_vectorised(E, A, G), rtol=1e-10)
    assert isinstance(r, SweepResult) and not r.errors


def test_dask_local_cluster_executor_matches_serial(serial_beta2):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ex = client.get_executor()
        r = sweep(beta2_of, GRID, executor=ex)
        summary = sweep(BranchSummary(8), {"eps": 0.1, "alpha": 0.2, "gamma": [3.0, 5.0]},
                        executor=ex, chunksize=1)
    np.testing.assert_array_equal(r.values, serial_beta2.values)
    assert [e.message for e in r.errors] == [e.message for e in serial_beta2.errors]
    local = sweep(BranchSummary(8), {"eps": 0.1, "alpha": 0.2, "gamma": [3.0, 5.0]})
    np.testing.assert_allclose(summary.values, local.values, rtol=1e-9)
