"""AUTO-07p on the rod (peer benchmark, not library API).

The problem is ``auto_rod/rod.f90`` (the first-order form of the
Euler-Lagrange equations eq. (eq:2) of eq. (wtot), eta as a computed
parameter through an integral condition) with the constants files
``auto_rod/c.rod.1`` (trivial branch, branch point) and ``auto_rod/c.rod.2``
(branch switching, folded half-branch to its end).  The files hold the
canonical case (eps, alpha, gamma) = (0.1, 0.2, 5).

Two ways to run it, both timed by ``benchmarks/bench_peers.py``:

``python``  AUTO's own Python driver (``$AUTO_DIR/python/auto``), what a user
            of AUTO writes: ``r1 = run(e='rod', c='rod.1')``,
            ``run(r1('BP1'), c='rod.2', UZR=..., UZSTOP=...)``;
``exe``     the compiled ``rod.exe`` run twice by subprocess, constants in
            ``fort.2``, restart solution in ``fort.3``, results read from
            ``fort.7``: the Fortran alone plus process start.

Build (once, outside the repository)::

    git clone <auto-07p> /work/scratch/auto && cd /work/scratch/auto
    apt-get install -y gfortran
    ./configure --disable-plaut --disable-plaut04 --disable-gui && make

``GALERKIN_ROD_AUTO_DIR`` points at the build (default ``/work/scratch/auto``).
AUTO runs with ``OMP_NUM_THREADS=1`` (two threads are 13 times slower on
this problem and machine).
"""
from __future__ import annotations

import contextlib
import glob
import io
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PROBLEM = os.path.join(HERE, "auto_rod")
AUTO_DIR = os.environ.get("GALERKIN_ROD_AUTO_DIR", "/work/scratch/auto")

#: constants that differ between the runs of the benchmark (on top of c.rod.1 / c.rod.2)
SETTINGS = {
    "baseline": dict(NTST=50, NCOL=4, EPSL=1e-7, EPSU=1e-7, EPSS=1e-5),
    "tight": dict(NTST=50, NCOL=4, EPSL=1e-7, EPSU=1e-7, EPSS=1e-7),
}
#: AUTO's integer codes of special points in fort.7 (TY column)
TYPES = {1: "BP", 2: "LP", 3: "HB", 4: "RG", -4: "UZ", 5: "LP", 6: "BP", 7: "PD", 8: "TR",
         9: "EP", -9: "MX"}


def available():
    """``(True, "")`` if AUTO is built at AUTO_DIR, else ``(False, why)``."""
    need = [os.path.join(AUTO_DIR, "cmds", "cmds.make"),
            os.path.join(AUTO_DIR, "python", "auto", "__init__.py")]
    missing = [p for p in need if not os.path.exists(p)]
    if not glob.glob(os.path.join(AUTO_DIR, "lib", "*.o")):
        missing.append(os.path.join(AUTO_DIR, "lib", "*.o"))
    if missing:
        return False, (f"AUTO-07p not built at GALERKIN_ROD_AUTO_DIR = {AUTO_DIR!r} "
                       f"(missing {', '.join(missing)})")
    if shutil.which("make") is None:
        return False, "AUTO-07p needs 'make' on PATH"
    return True, ""


def version():
    """AUTO's version string and the git commit of the build, when it is a checkout."""
    out = {"auto_dir": AUTO_DIR}
    try:
        with open(os.path.join(AUTO_DIR, "configure")) as fh:
            for line in fh:
                if line.startswith("PACKAGE_VERSION="):
                    out["version"] = line.split("=", 1)[1].strip().strip("'\"")
                    break
    except OSError:
        pass
    for key, args in (("commit", ["rev-parse", "HEAD"]), ("describe", ["describe", "--tags"])):
        try:
            out[key] = subprocess.run(["git", "-C", AUTO_DIR, *args], capture_output=True,
                                      text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            pass
    try:
        out["gfortran"] = subprocess.run(["gfortran", "--version"], capture_output=True,
                                         text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        pass
    return out


def environment():
    """The environment AUTO runs in: ours with OMP_NUM_THREADS=1 and AUTO_DIR."""
    env = dict(os.environ, OMP_NUM_THREADS="1", AUTO_DIR=AUTO_DIR)
    return env


def prepare(run_dir):
    """Copy the problem into ``run_dir`` and build ``rod.exe``; returns the build time [s]."""
    os.makedirs(run_dir, exist_ok=True)
    for name in ("rod.f90", "c.rod.1", "c.rod.2"):
        shutil.copy(os.path.join(PROBLEM, name), os.path.join(run_dir, name))
    for stale in ("rod.o", "rod.exe"):
        with contextlib.suppress(FileNotFoundError):
            os.remove(os.path.join(run_dir, stale))
    t = time.perf_counter()
    subprocess.run(["make", "-s", "-f", os.path.join(AUTO_DIR, "cmds", "cmds.make"),
                    "EQUATION_NAME=rod", "rod.exe"], cwd=run_dir, env=environment(), check=True,
                   capture_output=True)
    if not os.path.exists(os.path.join(run_dir, "rod.exe")):
        raise RuntimeError(f"building rod.exe in {run_dir} failed")
    return time.perf_counter() - t


def _second_run_constants(etas):
    """UZR / UZSTOP of run 2: user points at ``etas``, stop at the last (None: to the end)."""
    if etas is None:
        return {}
    etas = sorted(float(e) for e in etas)
    out = {"UZSTOP": {2: [-0.001, etas[-1]]}}
    if len(etas) > 1:
        out["UZR"] = {2: etas[:-1]}
    return out


def _points(rows):
    """Special points of a run as dicts (type, label, sigma = PAR(1), eta = PAR(2))."""
    return [dict(type=TYPES.get(ty, str(ty)), label=lab, sigma=s, eta=e)
            for ty, lab, s, e in rows]


def _summary(bp_rows, run2_rows, steps):
    bp = [p for p in _points(bp_rows) if p["type"] == "BP"]
    pts = _points(run2_rows)
    end = pts[-1] if pts else None
    return dict(branch_point=bp[0] if bp else None, points=[p for p in pts if p["type"] == "UZ"],
                end=end, end_type=end["type"] if end else None, steps=steps)


@contextlib.contextmanager
def _cwd(path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


_AUTO = None


def _auto_module():
    """AUTO's Python driver (``$AUTO_DIR/python/auto``), imported once."""
    global _AUTO
    if _AUTO is None:
        os.environ["AUTO_DIR"] = AUTO_DIR
        os.environ["OMP_NUM_THREADS"] = "1"      # inherited by rod.exe
        sys.path.insert(0, os.path.join(AUTO_DIR, "python"))
        with contextlib.redirect_stdout(io.StringIO()):
            import auto
        _AUTO = auto
    return _AUTO


def run_python(run_dir, etas=None, settings="baseline"):
    """The job through AUTO's Python driver; ``etas=None`` is the branch to its end."""
    auto = _auto_module()
    s = SETTINGS[settings]
    with _cwd(run_dir), contextlib.redirect_stdout(io.StringIO()):
        r1 = auto.run(e="rod", c="rod.1", **s)
        bp = r1("BP1")
        r2 = auto.run(bp, c="rod.2", **s, **_second_run_constants(etas))
    rows1 = [(6, sol["LAB"], sol["PAR(1)"], sol["PAR(2)"]) for sol in r1("BP")]
    rows2, steps = [], 0
    for sol in r2():
        ty = {"UZ": -4, "MX": -9, "EP": 9, "BP": 6, "LP": 5}.get(sol["TY"], 0)
        rows2.append((ty, sol["LAB"], sol["PAR(1)"], sol["PAR(2)"]))
    steps = len(r2[0]) if len(r2) else 0
    return _summary(rows1, rows2, steps)


def _constants_text(name, overrides):
    """c-file text with ``overrides`` appended (AUTO reads later keys over earlier ones)."""
    with open(os.path.join(PROBLEM, name)) as fh:
        text = fh.read()
    lines = [f"{k}={v!r}" if not isinstance(v, dict) else f"{k}={v}" for k, v in overrides.items()]
    return text + "\n".join(lines) + "\n"


def _read_fort7(path):
    """(special-point rows (TY, LAB, PAR(1), PAR(2)), number of points) of a fort.7 file."""
    rows, n = [], 0
    with open(path) as fh:
        for line in fh:
            f = line.split()
            if len(f) < 6 or f[0] == "0":
                continue
            try:
                ty, lab = int(f[2]), int(f[3])
                s, e = float(f[4].replace("D", "E")), float(f[-1].replace("D", "E"))
            except ValueError:
                continue
            n += 1
            if ty != 0:
                rows.append((ty, lab, s, e))
    return rows, n


def run_exe(run_dir, etas=None, settings="baseline"):
    """The job by running ``rod.exe`` directly (fort.2 / fort.3 / fort.7)."""
    env, exe = environment(), os.path.join(run_dir, "rod.exe")
    s = SETTINGS[settings]

    def once(constants, restart):
        with open(os.path.join(run_dir, "fort.2"), "w") as fh:
            fh.write(constants)
        if restart is None:
            with contextlib.suppress(FileNotFoundError):
                os.remove(os.path.join(run_dir, "fort.3"))
        else:
            shutil.copy(restart, os.path.join(run_dir, "fort.3"))
        subprocess.run([exe], cwd=run_dir, env=env, check=True, stdout=subprocess.DEVNULL)
        return _read_fort7(os.path.join(run_dir, "fort.7"))

    rows1, _ = once(_constants_text("c.rod.1", s), None)
    s1 = os.path.join(run_dir, "s.run1")
    shutil.copy(os.path.join(run_dir, "fort.8"), s1)
    bp = [r for r in rows1 if r[0] in (1, 6)]
    if not bp:
        return _summary(rows1, [], 0)
    rows2, n2 = once(_constants_text("c.rod.2", dict(s, IRS=bp[0][1],
                                                     **_second_run_constants(etas))), s1)
    return _summary(rows1, rows2, n2)
