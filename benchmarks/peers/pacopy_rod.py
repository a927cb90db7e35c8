"""pacopy 0.1.2 driving galerkin_rod's own discretisation (peer benchmark, not library API).

pacopy's problem protocol is ``f(u, lmbda)``, ``df_dlmbda(u, lmbda)``,
``jacobian_solver(u, lmbda, rhs)``, ``inner(a, b)`` and ``norm2_r(r)``; here
``u`` is the Galerkin coefficient vector ``a`` and ``lmbda = sigma``:

    f            = GalerkinRod.gradient(a, sigma)      (dE/da, eq. (eqb1))
    jacobian     = GalerkinRod.hessian(a, sigma)       (LU, one entry cached)
    df_dlmbda    = GalerkinRod.gradient_sigma(a)       (E is affine in sigma)

pacopy's ``branch_switching`` is a stub (``tangent`` is ``pass``), so the
folded branch is seeded from the library's pitchfork predictor: the branch
series ``GalerkinRod.series()`` at ``eta0`` gives the first point, and
pacopy's Euler-Newton (pseudo-arclength, tangent predictor) goes on from
there with sigma decreasing (beta2 < 0).  pacopy has no events and never
stops by itself: the callback below records ``(eta, sigma, margin)`` at
every accepted step, ``margin = GalerkinRod.legendre_margin`` (the
ellipticity test function), and stops the run when the margin turns
negative (the branch job) or when eta passes the last amplitude wanted
(the amplitude jobs).  The end point is the linear zero of the margin
between the last two steps; sigma at amplitudes is a cubic spline of the
recorded sigma(eta), mirrored to -eta (sigma is even in eta, Z2 symmetry).

Only the public API of galerkin_rod is used.
"""
from __future__ import annotations

import contextlib
import io

#: pacopy settings of the runs (see euler_newton's docstring); ds is in the
#: (a, sigma) norm, |a| ~ 5 eta along the branch
SETTINGS = {
    "baseline": dict(eta0=0.0025, stepsize0=-0.01, stepsize_max=0.02, newton_tol=1e-10,
                     max_newton_steps=5, max_steps=2000),
    "fine": dict(eta0=0.0025, stepsize0=-0.005, stepsize_max=0.005, newton_tol=1e-10,
                 max_newton_steps=5, max_steps=2000),
}


class _Stop(Exception):
    """Raised by the callback to end pacopy's otherwise endless loop."""


class RodProblem:
    """pacopy's problem protocol on a :class:`galerkin_rod.GalerkinRod`."""

    def __init__(self, rod):
        self.rod, self._key, self._lu = rod, None, None

    def f(self, u, lmbda):
        return self.rod.gradient(u, lmbda)

    def df_dlmbda(self, u, lmbda):
        return self.rod.gradient_sigma(u)

    def inner(self, a, b):
        return float(a @ b)

    def norm2_r(self, r):
        return float(r @ r)

    def jacobian_solver(self, u, lmbda, rhs):
        import scipy.linalg as sl
        key = (u.tobytes(), float(lmbda))
        if key != self._key:      # pacopy solves twice per Newton step with the same Jacobian
            self._lu, self._key = sl.lu_factor(self.rod.hessian(u, lmbda)), key
        return sl.lu_solve(self._lu, rhs)


def trace(params, eta_stop=None, settings="baseline"):
    """Run pacopy from the series seed; returns a dict (points, status, end point).

    ``eta_stop=None``: to the loss of ellipticity (margin < 0); otherwise
    until eta >= eta_stop.
    """
    import numpy as np
    import pacopy
    import galerkin_rod as gr

    cfg = dict(SETTINGS[settings])
    eta0 = cfg.pop("eta0")
    rod = gr.GalerkinRod(params)
    ser = rod.series()
    pts = []

    def callback(k, lmbda, u):
        eta = rod.amplitude(u)
        pts.append((eta, float(lmbda), rod.legendre_margin(u, lmbda)))
        if (eta_stop is None and pts[-1][2] <= 0.0) or (eta_stop is not None and eta >= eta_stop):
            raise _Stop

    status, reason = "max_steps", f"pacopy returned after max_steps = {cfg['max_steps']}"
    with contextlib.redirect_stdout(io.StringIO()):   # pacopy's corrector prints every step
        try:
            pacopy.euler_newton(RodProblem(rod), ser.a(eta0), float(ser.sigma(eta0)), callback,
                                verbose=False, **cfg)
        except _Stop:
            status = "stopped_by_callback"
            reason = ("legendre_margin < 0 (ellipticity lost)" if eta_stop is None
                      else f"eta >= {eta_stop}")
        except pacopy.newton.NewtonConvergenceError as exc:
            status, reason = "newton_failed", str(exc)
    p = np.array(pts)
    out = dict(status=status, reason=reason, steps=len(pts), eta=p[:, 0].tolist(),
               sigma=p[:, 1].tolist())
    if eta_stop is None and status == "stopped_by_callback":
        (e0, s0, m0), (e1, s1, m1) = pts[-2], pts[-1]
        w = m0 / (m0 - m1)
        out["end"] = dict(eta=e0 + w * (e1 - e0), sigma=s0 + w * (s1 - s0),
                          how="linear zero of legendre_margin between the last two steps")
    return out


def sigma_at(result, etas):
    """Cubic spline of the recorded sigma(eta), mirrored to -eta, at ``etas``."""
    import numpy as np
    from scipy.interpolate import CubicSpline
    e, s = np.asarray(result["eta"]), np.asarray(result["sigma"])
    order = np.argsort(e)
    e, s = e[order], s[order]
    return CubicSpline(np.concatenate((-e[::-1], e)), np.concatenate((s[::-1], s)))(etas).tolist()


def job(params, job_name, etas=None, settings="baseline"):
    """The benchmark jobs: ``branch`` (to the end) or ``points`` (sigma at ``etas``)."""
    if job_name == "branch":
        r = trace(params, None, settings)
        return dict(end=r.get("end"), status=r["status"], reason=r["reason"], steps=r["steps"])
    r = trace(params, max(etas), settings)
    return dict(sigma=sigma_at(r, etas), status=r["status"], reason=r["reason"], steps=r["steps"],
                how="cubic spline of the continuation steps' sigma(eta), mirrored to -eta")


def version():
    import pacopy
    return pacopy.__version__
