"""Tests of galerkin_rod.sweep: executors agree, errors are recorded, grids are validated."""
import concurrent.futures as cf
import io
import json
import math
import os
import signal
import sys
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from galerkin_rod.analytic import sigma_c
from galerkin_rod.params import CANONICAL, Params
from galerkin_rod.pitchfork import beta2 as beta2_vectorised
from galerkin_rod.sweep import (BRANCH_SUMMARY_FIELDS, FIRST_CREASE, BranchSummary, SweepFailure,
                                SweepResult, SweepWarning, beta2_of, branch_summary_of,
                                sigma_c_of, sweep)

GRID = {"eps": np.array([0.02, 0.1, 0.3]), "alpha": np.array([0.0, 0.5, 1.0]),
        "gamma": np.array([0.0, 0.5, 5.0, 20.0])}


def _square_vector(p):
    """A module-level (picklable) function with an array result of shape (2,)."""
    return np.array([p.eps, p.gamma ** 2])


def _ragged(p):
    return np.zeros(2 if p.gamma < 1 else 3)


def _exit_at_gamma_3(p):
    """Kills its worker process at gamma = 3 (os._exit skips every handler)."""
    if p.gamma == 3.0:
        os._exit(3)
    return p.eps * p.gamma


def _exit_late_at_gamma_3(p):
    """Kills its worker process at gamma = 3, after a second: by then the other worker has
    finished the other chunks (without the wait, a fast machine can lose the pool before
    any chunk has finished, and then nothing is left to keep)."""
    if p.gamma == 3.0:
        time.sleep(1.0)
        os._exit(3)
    return p.eps * p.gamma


def _sigkill_at_gamma_3(p):
    """The worker is killed by a signal at gamma = 3."""
    if p.gamma == 3.0:
        os.kill(os.getpid(), signal.SIGKILL)
    return p.eps * p.gamma


def _sys_exit_at_gamma_2(p):
    if p.gamma == 2.0:
        sys.exit(2)
    return p.eps * p.gamma


def _odd_first(p):
    """The first grid point returns shape (3,), all the others shape (2,)."""
    return np.zeros(3) if p.gamma == 1.0 else np.array([p.gamma, 1.0])


@pytest.fixture(scope="module")
def serial_beta2():
    with pytest.warns(SweepWarning, match=r"9 of 36 sweep points failed \(9 raised"):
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
    with pytest.warns(SweepWarning, match="1 of 3 sweep points failed"):
        r = sweep(_ragged, {"eps": 0.1, "alpha": 0.2, "gamma": [0.5, 2.0, 0.7]})
    assert r.result_shape == (2,)
    assert [e.index for e in r.errors] == [(1,)] and "shape (3,)" in r.errors[0].message
    assert r.errors[0].kind == "invalid"
    assert np.isnan(r.values[1]).all() and (r.values[[0, 2]] == 0).all()


def test_a_wrong_shape_at_the_first_point_does_not_condemn_the_others():
    with pytest.warns(SweepWarning, match="1 of 4 sweep points failed"):
        r = sweep(_odd_first, {"eps": 0.1, "alpha": 0.2, "gamma": [1.0, 2.0, 3.0, 4.0]})
    assert r.result_shape == (2,)
    assert [(e.index, e.kind) for e in r.errors] == [((0,), "invalid")]
    assert "shape (3,), but (2,) at 3 of 4 successful grid points" in r.errors[0].message
    np.testing.assert_array_equal(r.values[1:], [[2.0, 1.0], [3.0, 1.0], [4.0, 1.0]])


def test_non_numeric_result_is_an_error():
    with pytest.raises(SweepFailure, match="1 of 1 sweep points failed.*nothing succeeded") as info:
        sweep(lambda p: "crease", {"eps": 0.1, "alpha": 0.2, "gamma": [1.0]})
    r = info.value.result
    assert len(r.errors) == 1 and r.errors[0].message.startswith("TypeError")
    assert r.errors[0].kind == "invalid"


# ------------------------------------------------------------------ failures: warn, raise, all
def test_errors_raise_keeps_the_result_on_the_exception():
    g = {"eps": 0.1, "alpha": 0.2, "gamma": [0.0, 5.0]}
    with pytest.raises(SweepFailure, match=r"1 of 2 sweep points failed.*gamma=0\b") as info:
        sweep(beta2_of, g, errors="raise")
    r = info.value.result
    assert np.isnan(r.values[0]) and r.values[1] == pytest.approx(-3.41763, abs=1e-5)   # eq. (bpp)


def test_every_point_failing_raises_unless_ignored():
    g = {"eps": [0.1, 0.2], "alpha": 0.2, "gamma": 0.0}       # beta2 undefined at gamma = 0
    with pytest.raises(SweepFailure, match="2 of 2 sweep points failed"):
        sweep(beta2_of, g)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                         # no warning either
        r = sweep(beta2_of, g, errors="ignore")
    assert len(r.errors) == 2 and np.isnan(r.values).all()


def test_no_warning_without_failures():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sweep(sigma_c_of, GRID)


def test_errors_argument_is_checked():
    with pytest.raises(ValueError, match="errors = 'skip' is not one of 'warn', 'raise', 'ignore'"):
        sweep(sigma_c_of, GRID, errors="skip")


# ------------------------------------------------------------------ nothing lost
def test_system_exit_is_recorded_per_point_in_process_and_in_workers():
    g = {"eps": 0.1, "alpha": 0.2, "gamma": [1.0, 2.0, 3.0]}
    with pytest.warns(SweepWarning, match="1 of 3"):
        serial = sweep(_sys_exit_at_gamma_2, g)
    with cf.ProcessPoolExecutor(2) as ex, pytest.warns(SweepWarning, match="1 of 3"):
        procs = sweep(_sys_exit_at_gamma_2, g, executor=ex, chunksize=1)
    for r in (serial, procs):
        assert [(e.index, e.kind, e.message) for e in r.errors] == \
               [((1,), "raised", "SystemExit: the function called sys.exit(2)")]
        np.testing.assert_allclose(r.values[[0, 2]], [0.1, 0.3], rtol=1e-15)


@pytest.mark.parametrize("function", [_exit_at_gamma_3, _sigkill_at_gamma_3])
def test_a_dying_process_worker_loses_only_its_own_point(function):
    """Issue 11, item 7: 40 points, one kills its worker: the 39 others are kept."""
    g = {"eps": 0.1, "alpha": 0.2, "gamma": np.arange(1.0, 41.0)}
    with cf.ProcessPoolExecutor(2) as ex, pytest.warns(SweepWarning, match=r"1 of 40 .*1 lost"):
        r = sweep(function, g, executor=ex)                    # chunks of 5 points
    assert [(e.index, e.kind) for e in r.errors] == [((2,), "lost")]
    assert r.errors[0].message.startswith("BrokenProcessPool: a worker process died")
    assert "resubmitted alone, lost again" in r.errors[0].message
    expected = 0.1 * g["gamma"]
    expected[2] = np.nan
    np.testing.assert_allclose(r.values, expected, rtol=1e-15)


def test_without_resubmission_finished_points_are_still_kept():
    g = {"eps": 0.1, "alpha": 0.2, "gamma": np.arange(1.0, 41.0)}
    with cf.ProcessPoolExecutor(2) as ex, pytest.warns(SweepWarning, match="lost"):
        r = sweep(_exit_late_at_gamma_3, g, executor=ex, chunksize=5, resubmit=False)
    lost = [e.index[0] for e in r.errors]
    assert 2 in lost and all(e.kind == "lost" for e in r.errors)
    assert len(lost) + int(np.isfinite(r.values).sum()) == 40     # each point kept or recorded
    ok = np.isfinite(r.values)
    np.testing.assert_allclose(r.values[ok], 0.1 * g["gamma"][ok], rtol=1e-15)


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
        threads = sweep(beta2_of, GRID, executor=ex, chunksize=chunksize, errors="ignore")
    with cf.ProcessPoolExecutor(2) as ex:
        procs = sweep(beta2_of, GRID, executor=ex, chunksize=chunksize, errors="ignore")
    for r in (threads, procs):
        np.testing.assert_array_equal(r.values, serial_beta2.values)
        assert [(e.index, e.message) for e in r.errors] == \
               [(e.index, e.message) for e in serial_beta2.errors]


def test_process_executor_rejects_unpicklable_function():
    with cf.ProcessPoolExecutor(1) as ex:
        with pytest.raises(TypeError, match="cannot be pickled.*module-level"):
            sweep(lambda p: p.eps, {"eps": 0.1, "alpha": 0.2, "gamma": [1.0]}, executor=ex)


def test_progress_callable():
    calls = []
    with cf.ThreadPoolExecutor(2) as ex:
        sweep(sigma_c_of, GRID, executor=ex, chunksize=7, progress=lambda d, t: calls.append((d, t)))
    assert calls[0] == (0, 36) and calls[-1] == (36, 36)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and len(calls) == 1 + math.ceil(36 / 7)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_true_is_a_tqdm_bar_on_a_terminal_stderr(monkeypatch):
    pytest.importorskip("tqdm")
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    sweep(sigma_c_of, GRID, progress=True)
    text = term.getvalue()
    assert "sweep: 100%" in text and "36/36" in text and "point" in text


def test_progress_true_is_quiet_when_stderr_is_not_a_terminal(monkeypatch, capfd):
    pytest.importorskip("tqdm")
    pipe = io.StringIO()                         # isatty() is False
    monkeypatch.setattr(sys, "stderr", pipe)
    sweep(sigma_c_of, GRID, progress=True)
    assert pipe.getvalue() == ""
    assert capfd.readouterr().err == ""


def test_progress_true_without_tqdm_runs_silently(monkeypatch):
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    monkeypatch.setitem(sys.modules, "tqdm", None)            # import tqdm -> ImportError
    r = sweep(sigma_c_of, GRID, progress=True)
    assert term.getvalue() == "" and r.values.shape == (3, 3, 4)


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
              {"eps": 0.3, "alpha": 1.0, "gamma": [20.0]}, errors="ignore")
    assert r.errors and "outside sigma_bounds" in r.errors[0].message
    assert np.isnan(r.values).all()


# ------------------------------------------------------------------ JSON, xarray, pandas
def test_json_uses_the_branch_files_nan_convention_and_round_trips(serial_beta2):
    d = serial_beta2.to_json_dict()
    text = json.dumps(d, allow_nan=False)               # strict JSON
    assert d["dims"] == ["eps", "alpha", "gamma"]
    assert d["values"][0][0][0] == {"$float": "nan"}    # as in galerkin_rod.branch headers
    assert d["values"][1][0][3] == serial_beta2.values[1, 0, 3]
    assert len(d["errors"]) == 9 and d["errors"][0]["params"]["gamma"] == 0.0
    back = SweepResult.from_json_dict(json.loads(text))
    np.testing.assert_array_equal(back.values, serial_beta2.values)      # NaN where NaN
    assert back.dims == serial_beta2.dims and back.errors == serial_beta2.errors
    inf = SweepResult.from_json_dict(json.loads(json.dumps(sweep(sigma_c_of, GRID).to_json_dict())))
    assert np.isposinf(inf.values[:, :, 0]).all()        # sigma_c = inf at gamma = 0


def test_to_xarray_labels_the_grid(serial_beta2):
    xr = pytest.importorskip("xarray")
    da = serial_beta2.to_xarray(name="beta2")
    assert isinstance(da, xr.DataArray) and da.dims == ("eps", "alpha", "gamma")
    assert da.name == "beta2" and da.attrs["n_errors"] == 9
    assert float(da.sel(eps=0.1, alpha=0.5, gamma=5.0)) == \
        pytest.approx(float(beta2_vectorised(0.1, 0.5, 5.0)), rel=1e-12)
    assert not bool(da.ok.sel(gamma=0.0).any()) and bool(da.ok.sel(gamma=5.0).all())
    r = sweep(_square_vector, {"eps": [0.1, 0.2], "alpha": 0.5, "gamma": [1.0, 3.0]})
    da = r.to_xarray(result_dims=("field",), result_coords={"field": ["eps", "gamma^2"]})
    assert da.dims == ("eps", "gamma", "field") and float(da.alpha) == 0.5
    assert float(da.sel(eps=0.2, gamma=3.0, field="gamma^2")) == 9.0
    with pytest.raises(ValueError, match="result_dims"):
        r.to_xarray(result_dims=("a", "b"))


def test_to_pandas_series_and_frame():
    pd = pytest.importorskip("pandas")
    r = sweep(sigma_c_of, {"eps": [0.05, 0.1], "alpha": 0.2, "gamma": [1.0, 5.0]})
    s = r.to_pandas()
    assert isinstance(s, pd.Series) and s.index.names == ["eps", "gamma"]
    assert round(s.loc[(0.1, 5.0)], 4) == 0.2707                             # Table 1
    assert s.attrs["fixed"] == {"alpha": 0.2}
    v = sweep(_square_vector, {"eps": 0.1, "alpha": 0.5, "gamma": [1.0, 3.0]})
    df = v.to_pandas(columns=["eps", "gamma2"])
    assert list(df.columns) == ["eps", "gamma2"] and df.loc[3.0, "gamma2"] == 9.0
    with pytest.raises(ValueError, match="got 1 column names for results of length 2"):
        v.to_pandas(columns=["x"])
    with pytest.raises(ValueError, match="at least one swept axis"):
        sweep(sigma_c_of, {"eps": 0.1, "alpha": 0.2, "gamma": 5.0}).to_pandas()


@pytest.mark.parametrize("method, module", [("to_xarray", "xarray"), ("to_pandas", "pandas")])
def test_missing_optional_library_names_the_extra(serial_beta2, monkeypatch, method, module):
    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ImportError, match=rf"{method} needs {module}.*galerkin_rod\[xarray\]"):
        getattr(serial_beta2, method)()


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
        r = sweep(beta2_of, GRID, executor=ex, errors="ignore")
        summary = sweep(BranchSummary(8), {"eps": 0.1, "alpha": 0.2, "gamma": [3.0, 5.0]},
                        executor=ex, chunksize=1)
    np.testing.assert_array_equal(r.values, serial_beta2.values)
    assert [e.message for e in r.errors] == [e.message for e in serial_beta2.errors]
    local = sweep(BranchSummary(8), {"eps": 0.1, "alpha": 0.2, "gamma": [3.0, 5.0]})
    np.testing.assert_allclose(summary.values, local.values, rtol=1e-9)


def test_a_point_that_kills_its_dask_worker_is_recorded_not_the_sweep_lost():
    distributed = pytest.importorskip("distributed")
    import dask
    # one death per task is enough to call it a KilledWorker (default 3: slower, same outcome)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                     dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client, pytest.warns(SweepWarning, match="1 of 8"):
        r = sweep(_exit_at_gamma_3, {"eps": 0.1, "alpha": 0.2, "gamma": np.arange(1.0, 9.0)},
                  executor=client.get_executor(), chunksize=2)
    assert [(e.index, e.kind) for e in r.errors] == [((2,), "lost")]
    assert r.errors[0].message.startswith("KilledWorker")
    expected = 0.1 * np.arange(1.0, 9.0)
    expected[2] = np.nan
    np.testing.assert_allclose(r.values, expected, rtol=1e-15)
