"""Shared by the validation scripts: where results go and how claims are recorded.

Every script writes ``validation/results/<name>.json`` holding its data and a
list ``claims`` of rows ``{claim, paper, ours, difference, verdict, source}``;
``galerkin-rod validate`` runs the scripts and tabulates those rows in
``validation/README.md``.
"""
from __future__ import annotations

import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "validation" / "results"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def claim(claim, paper, ours, difference, verdict, source):
    """One row of the validation table (all fields are short strings)."""
    return dict(claim=claim, paper=str(paper), ours=str(ours), difference=str(difference),
                verdict=verdict, source=source)


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def write(name, data, claims):
    """Write ``results/<name>.json`` with ``data`` and ``claims``; return its path."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"{name}.json"
    with open(path, "w") as fh:
        json.dump(dict(data, claims=claims), fh, indent=2, default=_default)
    return path


def figure(name):
    """A new Agg figure and the path it should be saved to."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    OUT.mkdir(parents=True, exist_ok=True)
    return plt, OUT / f"{name}.png"


def finish(fig, path, claims):
    """Lay out and save the figure, then print the claim rows.

    A figure made with a layout engine (e.g. ``layout="constrained"``) keeps it."""
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=120)
    for row in claims:
        print(row)


def load_results(name):
    """The saved ``results/<name>.json`` as a dict (what the script's ``plot`` drew from)."""
    with open(OUT / f"{name}.json") as fh:
        return json.load(fh)


def plot_only(name, plot):
    """With ``--plot-only`` on the command line, redraw ``results/<name>.png`` from the saved
    JSON by ``plot(res, claims)`` without recomputing anything; return whether it did."""
    if "--plot-only" not in sys.argv[1:]:
        return False
    res = load_results(name)
    plot(res, res.get("claims", []))
    return True


def publish(name, res, t0, make_claims, plot):
    """The end of a script's run: the wall time into ``res``, its claims, the JSON, the figure."""
    import time
    res["seconds"] = time.perf_counter() - t0
    claims = make_claims(res)
    write(name, res, claims)
    plot(res, claims)
    print(f"{res['seconds']:.1f} s")
    return claims
