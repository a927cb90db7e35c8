"""Branch save/load (format galerkin_rod.branch v1), Branch helpers and plot_branch."""
import json
import math
import os

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st

from galerkin_rod import Params
from galerkin_rod.branch import FORMAT_NAME, Branch, Event, jsonable
from galerkin_rod.continuation import trace_branch
from test_continuation import SETTINGS, Toy


@pytest.fixture(scope="module")
def toy():
    return Toy(xb=0.4)


@pytest.fixture(scope="module")
def branch(toy):
    br = trace_branch(toy, SETTINGS)
    br.metadata["params"] = jsonable(Params(0.1, 0.2, 5.0))
    return br


def assert_same(b1, b2):
    for k in ("sigma", "eta", "solutions", "n_negative", "stable"):
        x, y = getattr(b1, k), getattr(b2, k)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), k
    assert list(b1.event_values) == list(b2.event_values)
    for k in b1.event_values:
        assert b1.event_values[k].dtype == b2.event_values[k].dtype
        assert np.array_equal(b1.event_values[k], b2.event_values[k], equal_nan=True), k
    assert b1.events == b2.events
    assert jsonable(b1.metadata) == b2.metadata
    assert (b1.status, b1.stop_reason) == (b2.status, b2.stop_reason)


def test_round_trip_traced_branch(tmp_path, branch):
    path = tmp_path / "toy.branch"           # no ".npz" is appended
    branch.save(path)
    assert path.exists() and not (tmp_path / "toy.branch.npz").exists()
    back = Branch.load(path)
    assert_same(branch, back)
    assert back.solutions.dtype == np.float64 and back.n_negative.dtype == np.int64
    assert back.stable.dtype == np.bool_
    assert back.metadata["settings"]["event_tol"] == SETTINGS.event_tol
    assert back.metadata["params"] == {"eps": 0.1, "alpha": 0.2, "gamma": 5.0}
    assert any(e.a is not None for e in back.events)
    # the file is a plain npz readable without pickle, with a JSON header
    with np.load(path, allow_pickle=False) as z:
        header = json.loads(str(z["header"][()]))
    assert header["format"] == FORMAT_NAME and header["version"] == 1


def test_round_trip_non_finite_values(tmp_path):
    br = Branch(np.array([0.3, 0.2]), np.array([0.0, 0.1]), np.zeros((2, 2)),
                np.array([0, 1]), np.array([True, False]),
                {"fold": np.array([np.nan, -1.0])},
                [Event("stop", np.nan, np.nan, "why", (np.nan, np.inf), False)],
                {"sigma_bounds": (-np.inf, np.inf), "x": np.float32(1.5)}, "failed", "why")
    br.save(tmp_path / "b.npz")
    back = Branch.load(tmp_path / "b.npz")
    assert_same(br, back)
    assert back.metadata["sigma_bounds"] == [-math.inf, math.inf]


@hsettings(max_examples=20)
@given(npts=st.integers(0, 6), n=st.integers(1, 4), seed=st.integers(0, 2 ** 16))
def test_round_trip_random_branches(tmp_path_factory, npts, n, seed):
    rng = np.random.default_rng(seed)
    nneg = rng.integers(0, 3, npts)
    events = [Event("crease", rng.normal(), rng.normal(), "m", (0.0, 1e-10), True, rng.normal(size=n), 0),
              Event("stop", 0.0, 0.1, "done", (0.0, 0.0), True, None, -1)]
    br = Branch(rng.normal(size=npts), rng.normal(size=npts), rng.normal(size=(npts, n)), nneg,
                nneg == 0, {"crease": rng.normal(size=npts), "ellipticity": rng.normal(size=npts)},
                events, {"n_modes": n, "surface": "exact"}, "completed", "done")
    path = tmp_path_factory.mktemp("rt") / "r.npz"
    br.save(path)
    assert_same(br, Branch.load(path))


# ----------------------------------------------------------------------- bad files
def test_truncated_file(tmp_path, branch):
    good = tmp_path / "good.npz"
    branch.save(good)
    data = good.read_bytes()
    for cut in (len(data) // 2, len(data) - 30, 10):
        bad = tmp_path / f"cut{cut}.npz"
        bad.write_bytes(data[:cut])
        with pytest.raises(ValueError, match=f"cut{cut}.npz"):
            Branch.load(bad)


def test_foreign_and_corrupt_files(tmp_path, branch):
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.arange(3))
    with pytest.raises(ValueError, match="foreign.npz.*no 'header'"):
        Branch.load(foreign)
    single = tmp_path / "single.npy"
    np.save(single, np.arange(3))
    with pytest.raises(ValueError, match="single .npy"):
        Branch.load(single)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(ValueError, match="junk.npz"):
        Branch.load(junk)
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        Branch.load(tmp_path / "missing.npz")


def test_text_and_random_bytes_are_not_branch_files(tmp_path):
    text = tmp_path / "notes.npz"
    text.write_text("sigma, eta\n0.27, 0.0\n")
    rnd = tmp_path / "random.bin"
    rnd.write_bytes(np.random.default_rng(0).bytes(4096))
    pickled = tmp_path / "obj.npy"
    np.save(pickled, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    for path in (text, rnd, pickled):
        with pytest.raises(ValueError, match=f"{path.name}: not a branch file") as exc:
            Branch.load(path)
        assert "pickled" not in str(exc.value)


def test_save_is_atomic(tmp_path, branch, monkeypatch):
    """An interrupted save leaves the old file intact and no temporary file behind."""
    path = tmp_path / "b.npz"
    branch.save(path)
    before = path.read_bytes()
    real = np.savez_compressed

    def dies_half_way(fh, **arrays):
        real(fh, **{k: arrays[k] for k in list(arrays)[:2]})
        raise KeyboardInterrupt
    monkeypatch.setattr(np, "savez_compressed", dies_half_way)
    with pytest.raises(KeyboardInterrupt):
        branch.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.npz"]
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask       # like open(), not mkstemp's 0600
    with pytest.raises(FileNotFoundError):
        branch.save(tmp_path / "no" / "dir" / "b.npz")


def _rewrite(src, dst, edit_header=None, drop=()):
    with np.load(src, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files if k not in drop}
    if edit_header is not None:
        h = json.loads(str(data["header"][()]))
        edit_header(h)
        data["header"] = np.array(json.dumps(h))
    np.savez(dst, **data)


def test_wrong_version_format_and_missing_keys(tmp_path, branch):
    good = tmp_path / "good.npz"
    branch.save(good)
    _rewrite(good, tmp_path / "v2.npz", lambda h: h.update(version=2))
    with pytest.raises(ValueError, match="v2.npz.*version 2 is not supported"):
        Branch.load(tmp_path / "v2.npz")
    _rewrite(good, tmp_path / "fmt.npz", lambda h: h.update(format="other.tool"))
    with pytest.raises(ValueError, match="fmt.npz.*foreign file format 'other.tool'"):
        Branch.load(tmp_path / "fmt.npz")
    _rewrite(good, tmp_path / "noeta.npz", drop=("eta",))
    with pytest.raises(ValueError, match="noeta.npz.*missing entries.*'eta'"):
        Branch.load(tmp_path / "noeta.npz")
    _rewrite(good, tmp_path / "noev.npz", lambda h: h.pop("events"))
    with pytest.raises(ValueError, match="noev.npz.*header.events"):
        Branch.load(tmp_path / "noev.npz")
    with np.load(good) as z:
        data = {k: z[k] for k in z.files}
    np.savez(tmp_path / "badjson.npz", **dict(data, header=np.array("{not json")))
    with pytest.raises(ValueError, match="badjson.npz.*not valid branch JSON"):
        Branch.load(tmp_path / "badjson.npz")
    data["eta"] = data["eta"][:-1]
    np.savez(tmp_path / "short.npz", **data)
    with pytest.raises(ValueError, match="short.npz.*Branch.eta has shape"):
        Branch.load(tmp_path / "short.npz")


def test_unserialisable_metadata_and_bad_shapes(tmp_path):
    br = Branch(np.zeros(1), np.zeros(1), np.zeros((1, 2)), np.zeros(1, int), np.ones(1, bool),
                metadata={"f": object()})
    with pytest.raises(ValueError, match="metadata cannot be saved"):
        br.save(tmp_path / "x.npz")
    with pytest.raises(ValueError, match="solutions"):
        Branch(np.zeros(2), np.zeros(2), np.zeros((3, 2)), np.zeros(2, int), np.ones(2, bool))


# ------------------------------------------------------------------- helpers
def test_mirrored_is_an_involution_and_at(toy, branch):
    twice = branch.mirrored(toy.symmetry).mirrored(toy.symmetry)
    np.testing.assert_allclose(twice.solutions, branch.solutions, atol=1e-15)
    np.testing.assert_array_equal(twice.eta, branch.eta)
    i = 5
    mid = 0.5 * (branch.eta[i] + branch.eta[i + 1])
    sig, a = branch.at(mid)
    assert abs(sig - 0.5 * (branch.sigma[i] + branch.sigma[i + 1])) < 1e-15
    np.testing.assert_allclose(a, 0.5 * (branch.solutions[i] + branch.solutions[i + 1]))
    assert branch.at(branch.eta[3])[0] == branch.sigma[3]
    with pytest.raises(ValueError, match="outside the traced range"):
        branch.at(5.0)


# ------------------------------------------------------------------ plot_branch
def test_plot_branch_line_styles_follow_stability(tmp_path):
    from galerkin_rod.plotting import plot_branch
    toy = Toy()        # no z branch point: unstable up to the fold, stable beyond
    br = trace_branch(toy, SETTINGS)
    fig, ax = plot_branch(br, mirror=True)
    out = tmp_path / "branch.png"
    fig.savefig(out, dpi=60)
    assert out.stat().st_size > 1000
    lines = [ln for ln in ax.get_lines() if ln.get_gid() in ("stable", "unstable")]
    assert {ln.get_gid() for ln in lines} == {"stable", "unstable"}
    eta_f = toy.eta_fold
    for ln in lines:
        eta = np.abs(ln.get_ydata())            # sigma on x, eta on y
        if ln.get_gid() == "stable":
            assert ln.get_linestyle() == "-" and np.all(eta >= eta_f - 1e-8)
        else:
            assert ln.get_linestyle() == "--" and np.all(eta <= eta_f + 1e-8)
    assert any(np.any(ln.get_ydata() < 0) for ln in lines)       # the mirrored half
    kinds = {ln.get_gid() for ln in ax.get_lines() if str(ln.get_gid()).startswith("event:")}
    assert {"event:bifurcation", "event:fold", "event:stability", "event:crease"} <= kinds
    assert {t.get_text() for t in ax.get_legend().get_texts()} >= {"bifurcation", "fold"}
    # drawing into given axes, axes swapped
    fig2, ax2 = plot_branch(br, ax=ax, sigma_on_x=False, events=False)
    assert ax2 is ax and fig2 is fig
