"""Equilibria from the first integrals (M) and (C): an independent route.

Section 2.5 of the paper notes that the Euler-Lagrange system (eq:2) is
autonomous and has two first integrals,

    d_3 w(mu, mu', theta') = M                                  (eq. (M))
    w - mu' d_2 w - M theta' = C                                (eq. (C))

so that an equilibrium is a closed orbit of a one-degree-of-freedom system in
the phase plane (mu, p = mu').  This module turns that remark into a solver
that shares nothing with the modal Galerkin discretisation except the energy
density (:mod:`galerkin_rod.energy`):

* the orbit is parametrised by an angle, ``mu = mbar - Delta cos(phi)``
  between the turning points ``mu_min = mbar - Delta`` and
  ``mu_max = mbar + Delta``; on it ``p = v(phi) sin(phi)`` with ``v > 0``
  smooth and periodic, found pointwise from (C) with ``q = theta'`` from (M);
* then ``dx/dphi = Delta / v(phi)`` is smooth and periodic, so the period
  ``T``, the rotation ``theta(1) = oint q dx`` and the amplitude eta are
  trapezoidal sums in phi that converge spectrally -- no endpoint
  singularities remain;
* an equilibrium with the paper's boundary conditions is an orbit of period
  ``T = 1`` through ``mu0`` with ``oint q dx = 0``; together with the
  prescribed amplitude eta that is four equations for
  ``(mu_min, mu_max, M, sigma)``, solved by Newton's method.

Where the Legendre matrix of w in (mu', theta') becomes singular on the orbit
(``dC/dp = -p det L / w_qq = 0``), the level set of (C) folds and the smooth
orbit ceases to exist: this is the ``ellipticity`` limit of the branch.  The
test functions of the ``crease`` and ``ellipticity`` events are minima over
the orbit, evaluated here by the same spectral parametrisation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _kernels
from .analytic import critical_mode
from .energy import EnergyDensity
from .extrema import bracketed_root, local_minimum
from .newton import BROYDEN, Policy, newton
from .params import Params, check_scalar

__all__ = ["Orbit", "FirstIntegralRod", "FirstIntegralError"]

_TWO_PI = 2.0 * math.pi
#: Partials evaluated together (one monomial table): eq. (M) and its q-derivative, and on
#: the orbit w, w_p and the Legendre matrix (w_pp, w_pq, w_qq).
_Q_PARTIALS = ((2,), (2, 2))
_ORBIT_PARTIALS = ((), (1,), (1, 1), (1, 2), (2, 2))
_TURNING_PARTIALS = ((), (0,), (0, 0), (0, 2), (2, 2))
# For a density quadratic in q (the truncated surface of eq. (wtot)): the partials at q = 0 from
# which q of eq. (M) and the orbit's and the turning point's partials at that q follow exactly
# (Taylor in q ends at second order), one monomial table instead of three.
_ORBIT_Q0 = ((), (2,), (2, 2), (1,), (1, 2), (1, 2, 2), (1, 1), (1, 1, 2), (1, 1, 2, 2))
_TURNING_Q0 = ((), (2,), (2, 2), (0,), (0, 2), (0, 2, 2), (0, 0), (0, 0, 2), (0, 0, 2, 2))
_SADDLE_PARTIALS = ((0,), (0, 1), (1, 2), (0, 2), (2, 2), (1, 1))


#: An orbit narrower than this fraction of mu0 is evaluated with levels in extended precision.
THIN_ORBIT = 1e-3


class FirstIntegralError(RuntimeError):
    """The first-integral solver could not produce a converged orbit."""


@dataclass
class Orbit:
    """A closed orbit of (M), (C) and the equilibrium it represents.

    Attributes
    ----------
    mu_min, mu_max, M, sigma, C : float
        Turning points, first integrals and imbalance.
    phi, mu, p, q : ndarray
        Nodes in the orbit angle and the fields there (``p = mu'``,
        ``q = theta'``).
    dxdphi : ndarray
        ``Delta / v``; ``x`` advances by ``dxdphi * dphi``.
    period, rotation : float
        ``T = oint dx`` and ``oint theta' dx`` (1 and 0 at an equilibrium).
    eta : float
        Lyapunov-Schmidt amplitude ``<u, u_c> / <u_c, u_c>``.
    crease_margin : float
        ``min over the orbit of 1 - (eps/2) mu^2 |theta'|`` (0 at a crease).
    legendre_margin : float
        ``min over the orbit of det L / (|w_pp| w_qq)`` (0 where ellipticity fails;
        :meth:`galerkin_rod.energy.EnergyDensity.legendre_margin`).
    """

    mu_min: float
    mu_max: float
    M: float
    sigma: float
    C: float
    phi: np.ndarray
    mu: np.ndarray
    p: np.ndarray
    q: np.ndarray
    dxdphi: np.ndarray
    period: float
    rotation: float
    eta: float = math.nan
    crease_margin: float = math.nan
    legendre_margin: float = math.nan
    extra: dict = field(default_factory=dict, repr=False)


class FirstIntegralRod:
    """Equilibria of the rod from the first integrals (M) and (C).

    Parameters
    ----------
    params : Params
    surface : {"truncated", "exact"}
    n_nodes : int
        Nodes of the trapezoidal rule in the orbit angle (even).  The error
        decays exponentially while the branch is far from the ellipticity
        limit; use :meth:`converged` to check.

    Notes
    -----
    Only the energy density is shared with the Galerkin route, through
    :class:`galerkin_rod.energy.EnergyDensity`.
    """

    def __init__(self, params, surface="truncated", n_nodes=256):
        if not isinstance(params, Params):
            raise TypeError("params must be a galerkin_rod.Params")
        n = int(check_scalar("n_nodes", n_nodes, lo=8))
        if n % 2:
            raise ValueError(f"n_nodes = {n} must be even")
        self.params = params
        self.surface = surface
        self.w = EnergyDensity(params, surface)
        self.n_nodes = n
        self.mode = critical_mode(params)
        self.mu0 = self.mode.mu0
        self._quadratic_q = _is_quadratic_in_q(self.w, self.mu0, params)
        if self._quadratic_q:
            # at a turning point (m, p = 0, q = 0) only the pure powers of mu survive: their
            # exponents and the coefficients of the _TURNING_Q0 partials (w0 rows over w_sigma rows)
            ps = self.w.affine_polyset(_TURNING_Q0)
            E = np.array(ps.exps, dtype=np.int64).reshape(-1, 3)
            keep = (E[:, 1] == 0) & (E[:, 2] == 0)
            self._turning_powers = E[keep, 0].astype(float)
            self._turning_coeffs = np.ascontiguousarray(ps.C[:, keep])
            # the level C itself in extended precision (rows w0, w_q, w_qq of w0 and w_sigma)
            n = len(_TURNING_Q0)
            rows = [0, 1, 2, n, n + 1, n + 2]
            self._level_powers = E[keep, 0].astype(np.longdouble)
            self._level_coeffs = self._turning_coeffs[rows].astype(np.longdouble)
            # and on the orbit, from the q-free monomials of _ORBIT_Q0 (rows w0, w_q, w_qq, w_p,
            # w_pq, w_pqq): see _level_gap_on_orbit
            po = self.w.affine_polyset(_ORBIT_Q0)
            Eo = np.array(po.exps, dtype=np.int64).reshape(-1, 3)
            ko = Eo[:, 2] == 0
            n = len(_ORBIT_Q0)
            rows = [0, 1, 2, 3, 4, 5]
            self._orbit_exps = Eo[ko]
            # the twelve rows are sparse (a dozen non-zero coefficients): a long-double matmul
            # would cost 0.4 ms per evaluation, the sums of the non-zero terms 0.04 ms
            self._orbit_terms = _sparse_rows(po.C[rows + [n + r for r in rows]][:, ko])
        self._v_last = None
        self._delta_last = None
        self._partner_last = None
        self._v_good = None
        self._jacobian_last = None
        self._jacobian_chart = "turning"
        self._M0_affine = None
        self._partner_ext = None
        #: evaluate eq. (C) on the orbit in extended precision (set for solves in the saddle
        #: chart, where the p-dependent part of H is 1e-13 of H near the turning point)
        self.extended = False
        self._saddle_last = None

    def adopt(self, orb, other=None):
        """Start the next solve from ``orb`` (an orbit of this or another quadrature): its v
        by trigonometric interpolation onto this rod's nodes, its partner and uniform state,
        and ``other``'s kept Jacobian (the same equations, another quadrature).  Near a
        uniform state the pointwise Newton of :meth:`orbit` must start on the right branch of
        the level set; a constant start may not."""
        phi = _TWO_PI * (np.arange(self.n_nodes) + 0.5) / self.n_nodes
        v = _trig_interp(orb.extra["v"], phi)
        saddle = other._saddle_last if other is not None else self._saddle_last
        self._v_good = (v, 0.5 * (orb.mu_max - orb.mu_min), orb.mu_max, saddle)
        if other is not None:
            self._jacobian_last, self._jacobian_chart = other._jacobian_last, other._jacobian_chart
        return self

    # -- pointwise pieces ------------------------------------------------------
    def _q_of(self, mu, p, M, sigma, q=None):
        """theta' from eq. (M): solve d_3 w(mu, p, q) = M by Newton in q.

        The truncated density (wtot) is quadratic in theta', so ``d_3 w`` is
        affine in it and one Newton step from any start is the solution (to
        rounding); the exact surface iterates.
        """
        w = self.w
        if self._quadratic_q:                  # one step from q = 0 is exact
            wq, wqq = w.partials(mu, p, 0.0, sigma, _Q_PARTIALS)
            return (M - wq) / wqq
        q = np.zeros(np.broadcast(mu, p).shape) if q is None else q
        for _ in range(50):
            wq, wqq = w.partials(mu, p, q, sigma, _Q_PARTIALS)
            dq = (wq - M) / wqq
            q = q - dq
            if np.all(np.abs(dq) <= 1e-15 * (1.0 + np.abs(q))):
                break
        return q

    def _orbit_partials(self, mu, p, M, sigma, q=None):
        """``q`` of eq. (M) and ``(w, w_p, w_pp, w_pq, w_qq)`` there, on the orbit nodes.

        For a density quadratic in q, from one table of partials at ``q = 0``
        (:data:`_ORBIT_Q0`); else by :meth:`_q_of` and a second table.
        """
        if not self._quadratic_q:
            q = self._q_of(mu, p, M, sigma, q)
            return (q,) + tuple(self.w.partials(mu, p, q, sigma, _ORBIT_PARTIALS))
        w0, wq, wqq, wp, wpq, wpqq, wpp, wppq, wppqq = self.w.partials(mu, p, 0.0, sigma, _ORBIT_Q0)
        q = (M - wq) / wqq
        h = 0.5 * q
        return (q, w0 + q * (wq + h * wqq), wp + q * (wpq + h * wpqq),
                wpp + q * (wppq + h * wppqq), wpq + q * wpqq, wqq)

    def _H(self, mu, p, q, M, sigma):
        """Left-hand side of eq. (C): ``w - p d_2 w - M q``."""
        w = self.w
        return w(mu, p, q, sigma) - p * w.partial(mu, p, q, sigma, (1,)) - M * q

    def turning_value(self, mu, M, sigma):
        """``C`` at a turning point ``(mu, p = 0)`` (for the truncated surface in extended
        precision, ``np.longdouble``: differences of levels near a uniform state are 1e-11 of
        the level, and they decide which orbit a level is)."""
        if self._quadratic_q:
            V = self._level_coeffs @ (np.longdouble(mu) ** self._level_powers)
            w0, wq, wqq = V[:3] + np.longdouble(sigma) * V[3:]
            q = (np.longdouble(M) - wq) / wqq
            return w0 + q * (wq + 0.5 * q * wqq) - np.longdouble(M) * q
        return self._turning_q_and_partials(mu, M, sigma)[1]

    @property
    def _level_eps(self):
        """Rounding unit of the level evaluations (extended precision in the saddle chart)."""
        return float(np.finfo(np.longdouble if self.extended and self._quadratic_q else float).eps)

    def _level_gap_on_orbit(self, mu, p, M, sigma, C, with_q=False):
        """``H(mu, p) - C`` of eq. (C) on the orbit nodes in extended precision (``C`` from
        :meth:`turning_value`), for a density quadratic in q; with ``with_q`` also q of
        eq. (M), whose ``M - w_q`` cancels to 1e-6 of M at gamma = 1e4."""
        mu, p = mu.astype(np.longdouble), p.astype(np.longdouble)
        E = self._orbit_exps                   # q-free monomials: the q table is not needed
        k = E[:, 0]
        table = _kernels.monomials(E, min(int(k.min()), 0), max(int(k.max()), 0),
                                   int(E[:, 1].max()), 0, mu, p, None)
        V = [_sparse_row_sum(terms, table) for terms in self._orbit_terms]
        sig = np.longdouble(sigma)
        w0, wq, wqq, wp, wpq, wpqq = (V[r] + sig * V[6 + r] for r in range(6))
        M = np.longdouble(M)
        q = (M - wq) / wqq
        h = 0.5 * q
        H = w0 + q * (wq + h * wqq) - p * (wp + q * (wpq + h * wpqq)) - M * q
        return ((H - C).astype(float), q.astype(float)) if with_q else (H - C).astype(float)

    # -- the orbit ---------------------------------------------------------------
    def orbit(self, mu_min, mu_max, M, sigma, v_guess=None, margins=True):
        """Evaluate the orbit through the turning points for given M and sigma.

        Raises
        ------
        FirstIntegralError
            If the level set of (C) has no smooth branch between the turning
            points (e.g. past the ellipticity limit).
        """
        n = self.n_nodes
        phi = _TWO_PI * (np.arange(n) + 0.5) / n
        mbar, delta = 0.5 * (mu_min + mu_max), 0.5 * (mu_max - mu_min)
        if not delta > 0:
            raise FirstIntegralError(f"mu_max - mu_min = {2 * delta!r} must be > 0")
        mu = mbar - delta * np.cos(phi)
        s = np.sin(phi)
        C = self.turning_value(mu_min, M, sigma)
        # the nodes in extended precision for the level differences: near a turning point H - C
        # is set by mu - mu_min = Delta (1 - cos phi), 1e-5 of Delta at the first node, which a
        # double near mu0 = 47 carries to 2e-6 only when the orbit is 4e-4 wide (gamma = 1e4)
        ld = np.longdouble
        mu_ext = None
        if self.extended and self._quadratic_q:
            top = ld(mu_max)
            if self._partner_ext is not None and self._partner_ext[0] == mu_max:
                top = self._partner_ext[1]
            mu_ext = (ld(mu_min) + top) / 2 - (top - ld(mu_min)) / 2 * np.cos(phi).astype(ld)
        # initial v: from the linearisation, p^2 ~ -2 (d C/d mu)(mu - mu_min) / (d C / d(p^2))
        if v_guess is None:
            v_guess = self._v_last if self._v_last is not None else np.full(n, delta * _TWO_PI)
        v = np.array(v_guess, dtype=float) * (delta / self._delta_last if self._v_last is not None and v_guess is self._v_last else 1.0)
        q = None
        ok = False
        prev = np.inf
        # with extended levels: double-precision steps first, extended ones from a step of 1e-4
        # on (two or three of them: Newton converges quadratically from there)
        ext_phase, ext_start = False, 0
        for it in range(60):
            p = v * s
            q, w0, wp, pp, pq, qq = self._orbit_partials(mu, p, M, sigma, q)
            if ext_phase:
                F = self._level_gap_on_orbit(mu_ext, p, M, sigma, C) / (s * s)
            else:
                F = (w0 - p * wp - M * q - float(C)) / (s * s)  # eq. (C): H - C
            dF = -v * (pp * qq - pq * pq) / qq                   # dC/dp = -p det L / w_qq
            if np.any(~np.isfinite(dF)) or np.any(dF == 0):
                break
            dv = F / dF
            # damped step keeping v positive
            lim = np.where(dv > 0, 0.5 * v, np.inf)
            dv = np.clip(dv, -np.inf, lim)
            v = v - dv
            step = float(np.max(np.abs(dv) / np.abs(v)))
            if mu_ext is not None and not ext_phase:
                if step < 1e-4 or it >= 12:
                    ext_phase, prev, ext_start = True, np.inf, it
                continue
            if ext_phase and it - ext_start > EXTENDED_STEPS:
                break          # no quadratic convergence from a step of 1e-4: no smooth orbit
            # converged, or stagnating at the rounding level of C - H
            at_rounding = np.all(np.abs(F) * s * s <= 64 * self._level_eps * (1.0 + abs(float(C))))
            # (quadratic convergence: the next step would be ~ step^3 / prev^2, below rounding)
            if (step <= 1e-14 or (it > 3 and at_rounding and step > 0.3 * prev)
                    or (step < 1e-6 and step ** 3 < 1e-16 * prev * prev)):
                ok = True
                break
            prev = step
        if not ok or np.any(v <= 0) or np.any(~np.isfinite(v)):
            raise FirstIntegralError(
                "no smooth branch of the level set (C) between the turning points "
                f"(mu_min={mu_min:.12g}, mu_max={mu_max:.12g}, M={M:.12g}, sigma={sigma:.12g})")
        self._v_last, self._delta_last = v, delta
        p = v * s
        if self.extended and self._quadratic_q:
            q = self._level_gap_on_orbit(mu_ext, p, M, sigma, C, with_q=True)[1]
        else:
            q = self._q_of(mu, p, M, sigma, q)
        dxdphi = delta / v
        dphi = _TWO_PI / n
        period = float(np.sum(dxdphi) * dphi)
        rotation = float(np.sum(q * dxdphi) * dphi)
        orb = Orbit(mu_min, mu_max, M, sigma, float(C), phi, mu, p, q, dxdphi, period, rotation)
        orb.extra["v"] = v
        if margins:
            self.add_margins(orb)
        return orb

    def add_margins(self, orb):
        """Set ``crease_margin`` and ``legendre_margin`` (continuous minima over the orbit)."""
        orb.crease_margin = self._orbit_min(orb, self._crease_fn)
        orb.legendre_margin = self._orbit_min(orb, self._legendre_fn)
        return orb

    # -- event test functions on the orbit ---------------------------------------
    def _crease_fn(self, mu, p, q, sigma):
        return self.w.crease_margin(mu, q)

    def _legendre_fn(self, mu, p, q, sigma):
        return self.w.legendre_margin(mu, p, q, sigma)

    def fields_at(self, orb, phi):
        """(mu, p, q) at arbitrary orbit angles, by trigonometric interpolation of v."""
        phi = np.asarray(phi, dtype=float)
        v = _trig_interp(orb.extra["v"], phi)
        mbar, delta = 0.5 * (orb.mu_min + orb.mu_max), 0.5 * (orb.mu_max - orb.mu_min)
        mu = mbar - delta * np.cos(phi)
        p = v * np.sin(phi)
        q = self._q_of(mu, p, orb.M, orb.sigma)
        return mu, p, q

    def _orbit_min(self, orb, fn):
        """Minimum over the continuous orbit of fn(mu, p, q): node minimum, then
        :func:`galerkin_rod.extrema.local_minimum` on the trigonometric interpolant in the two
        neighbouring cells."""
        vals = fn(orb.mu, orb.p, orb.q, orb.sigma)
        j = int(np.argmin(vals))
        dphi = _TWO_PI / self.n_nodes
        return local_minimum(lambda t: fn(*self.fields_at(orb, t), orb.sigma), orb.phi[j], dphi,
                              float(vals[j]))

    def profile(self, orb):
        """x, xi = mu - mu0 and theta on the orbit nodes, x measured from mu = mu0, p > 0.

        Returns ``x`` (in [0, T)), ``xi``, ``theta`` and the node order, all
        sorted by x.
        """
        n = self.n_nodes
        dphi = _TWO_PI / n
        # x(phi) and theta(phi) by spectral integration of periodic integrands
        x_nodes = _spectral_cumint(orb.dxdphi, dphi)
        th_nodes = _spectral_cumint(orb.q * orb.dxdphi, dphi)
        mbar, delta = 0.5 * (orb.mu_min + orb.mu_max), 0.5 * (orb.mu_max - orb.mu_min)
        c = (mbar - self.mu0) / delta
        if not -1.0 < c < 1.0:
            raise FirstIntegralError(f"the orbit does not pass through mu0 = {self.mu0!r}")
        phi0 = math.acos(c)  # mu(phi0) = mu0 with p > 0 (phi0 in (0, pi))
        x0 = _spectral_eval(orb.dxdphi, dphi, phi0)
        th0 = _spectral_eval(orb.q * orb.dxdphi, dphi, phi0)
        x = np.mod(x_nodes - x0, orb.period)
        theta = th_nodes - th0
        return x, orb.mu - self.mu0, theta

    def amplitude(self, orb):
        """eta = <u, u_c> / <u_c, u_c>, by the trapezoidal rule in phi."""
        x, xi, theta = self.profile(orb)
        k = _TWO_PI
        integrand = xi * np.sin(k * x) + theta * self.mode.kappa * (1.0 - np.cos(k * x))
        return float(np.sum(integrand * orb.dxdphi) * (_TWO_PI / self.n_nodes) / self.mode.norm2)

    # -- equilibria --------------------------------------------------------------
    def _turning_q_and_partials(self, m, M, sigma):
        """At a turning point ``(m, p = 0)``: q from eq. (M), ``C``, ``w_mu`` and ``d w_mu / dm``.

        Along ``p = 0`` with ``q = q(m)`` from eq. (M), ``dC/dm = w_mu`` (the
        ``q`` terms cancel because ``w_q = M``) and ``d w_mu/dm = w_mumu -
        w_muq^2 / w_qq``.
        """
        w = self.w
        if self._quadratic_q:                  # one table at q = 0 (see _orbit_partials)
            V = self._turning_coeffs @ (float(m) ** self._turning_powers)
            n = len(_TURNING_Q0)
            w0, wq, wqq, d1, d13, d133, d11, d113, d1133 = (V[:n] + sigma * V[n:]).tolist()
            q = (M - wq) / wqq
            h = 0.5 * q
            w0, d1, d11, d13 = (w0 + q * (wq + h * wqq), d1 + q * (d13 + h * d133),
                                d11 + q * (d113 + h * d1133), d13 + q * d133)
            return q, w0 - M * q, d1, d11 - d13 * d13 / wqq
        q = self._q_of(m, 0.0, M, sigma)
        w0, d1, d11, d13, d33 = w.partials(m, 0.0, q, sigma, _TURNING_PARTIALS)
        return q, float(w0 - M * q), float(d1), float(d11 - d13 * d13 / d33)

    def _newton_1d(self, f_df, x0, lo, hi, scale=None):
        """Safeguarded Newton for a root in the bracket ``[lo, hi]`` (None if it leaves it).

        Converged at a step of 4e-16 |x|, or at the rounding floor of ``f``: steps
        below ``1e-12 scale`` that stop shrinking (``scale`` defaults to ``|x|``; the
        turning points pass the orbit's size, which at gamma = 1e4 is 1e-5 of ``|x|``).
        """
        x, prev = x0, math.inf
        scale = abs(x0) if scale is None else scale
        for _ in range(30):
            f, df = f_df(x)
            if not (df != 0 and math.isfinite(f) and math.isfinite(df)):
                return None
            dx = float(f / df)
            x = float(x - dx)
            if not lo < x < hi:
                return None
            # converged, or at the rounding floor of f (steps that stop shrinking)
            if abs(dx) <= 4e-16 * abs(x) or (abs(dx) <= 1e-12 * scale and abs(dx) > 0.5 * prev):
                return x
            prev = abs(dx)
        return None

    def center(self, M, sigma, mu_min):
        """Centre of the orbit through the turning point ``mu_min``: the first extremum of
        ``C(m)`` (the level of eq. (C) at ``(m, p = 0)``, ``dC/dm = w_mu``) above ``mu_min``.

        See :meth:`_first_return`; a stationary point of ``C(m)`` nearer to
        ``mu0`` may be a saddle of the level function (a uniform state the orbit
        must not cross), which is why the centre is not searched from ``mu0``.
        """
        return self._first_return(mu_min, M, sigma)[0]

    def _first_return(self, mu_min, M, sigma):
        """``(centre, partner)`` of the level set of (C) through ``(mu_min, 0)``.

        Walks up from ``mu_min`` along ``p = 0``: ``C(m) - C(mu_min)`` leaves 0
        with the sign ``s`` of ``w_mu(mu_min)``, ``dC/dm`` changes sign at the
        centre, and the level closes at the first ``m`` where ``C`` returns to
        ``C(mu_min)``, with slope ``-s`` all the way from the centre.  If the
        slope turns back before ``C`` returns, the level passes a saddle of the
        level function (``w_mu = 0`` at ``p = 0``: a uniform state) and does not
        close into an orbit around this centre.  Steps grow by 1.5 while
        nothing happens and shrink by 4 where a bracket is ambiguous (two sign
        changes within one step); roots are polished by :func:`_root`.

        Raises
        ------
        FirstIntegralError
            If there is no centre above ``mu_min`` or the level does not close.
        """
        s0 = self._turning_q_and_partials(mu_min, M, sigma)[2]
        C0 = self.turning_value(mu_min, M, sigma)
        if s0 == 0.0 or not math.isfinite(s0):
            raise FirstIntegralError(f"mu_min = {mu_min!r} is a stationary point of (C), not a turning point")
        s = math.copysign(1.0, s0)
        slope = lambda m: self._turning_q_and_partials(m, M, sigma)[2]
        gap = lambda m: float(self.turning_value(m, M, sigma) - C0)
        h0 = max(abs(self.mu0 - mu_min), 1e-9 * abs(self.mu0)) / 8.0
        hmin = 1e-13 * max(abs(mu_min), 1.0)
        # phase 1: the centre (first sign change of the slope)
        m, h, centre = mu_min, h0, None
        for _ in range(200):
            m_try = m + h
            try:
                sl = slope(m_try)
            except (ValueError, FloatingPointError):
                h *= 0.25
                continue
            if sl * s > 0:
                m, h = m_try, 1.5 * h
                continue
            centre = _root(slope, m, m_try)
            break
        if centre is None:
            raise FirstIntegralError(f"no orbit centre above mu_min = {mu_min!r} for M = {M!r}, "
                                     f"sigma = {sigma!r}")
        # phase 2: the partner (first return of C to C0, the slope keeping the sign -s)
        m, h = centre, max(centre - mu_min, hmin)
        for _ in range(400):
            m_try = m + h
            try:
                sl = self._turning_q_and_partials(m_try, M, sigma)[2]
                g = gap(m_try)
            except (ValueError, FloatingPointError):
                h *= 0.25
                continue
            if g * s <= 0.0:
                if sl * s < 0:
                    x = _root(gap, m, m_try)
                    return centre, x
                # C crossed back, but with the slope of a second crossing: the bracket holds a
                # saddle and two crossings (or more); look closer
            elif sl * s < 0:
                m, h = m_try, 1.5 * h
                continue
            if h <= hmin:
                break
            h *= 0.25
        raise FirstIntegralError(
            f"the level set (C) through mu_min = {mu_min!r} does not close around the centre "
            f"{centre!r} (it passes a saddle of the level function: a uniform state) for "
            f"M = {M!r}, sigma = {sigma!r}")

    def partner(self, mu_min, M, sigma):
        """The turning point ``mu_max > mu_min`` on the same level set of (C).

        Newton on ``C(m) = C(mu_min)`` (``dC/dm = w_mu`` at ``p = 0``) from the
        last partner, accepted if ``dC/dm`` has the opposite sign to that at
        ``mu_min`` and the root moved by less than the orbit's size (the two
        turning points lie on either side of the centre); else the walk of
        :meth:`_first_return`, which finds the *first* return of the level and
        refuses a level that passes a saddle before it returns.
        """
        slope_min = self._turning_q_and_partials(mu_min, M, sigma)[2]
        C = self.turning_value(mu_min, M, sigma)

        def f_df(m):
            return float(self.turning_value(m, M, sigma) - C), self._turning_q_and_partials(m, M, sigma)[2]

        last = self._partner_last
        if last is not None and last > mu_min:
            x = self._newton_1d(f_df, last, mu_min, math.inf, scale=last - mu_min)
            if (x is not None and x > mu_min and f_df(x)[1] * slope_min < 0
                    and abs(x - last) < 0.1 * (last - mu_min)):
                self._partner_last = x
                self._refine_partner(x, C, M, sigma)
                return x
        x = self._first_return(mu_min, M, sigma)[1]
        self._partner_last = x
        self._refine_partner(x, C, M, sigma)
        return x

    def _refine_partner(self, x, C, M, sigma):
        """The partner in extended precision (two Newton steps on the level from the double
        root ``x``), kept with ``x`` for :meth:`orbit`: a double near mu0 = 47 misses the
        level by ``C'(x)`` times half an ulp, which at the last node before the turning point
        is not small next to ``H - C`` (gamma = 1e4)."""
        if not (self.extended and self._quadratic_q):
            self._partner_ext = None
            return
        xl = np.longdouble(x)
        slope = self._turning_q_and_partials(x, M, sigma)[2]
        if slope != 0.0:
            for _ in range(2):
                xl = xl - (self.turning_value(xl, M, sigma) - C) / np.longdouble(slope)
        self._partner_ext = (x, xl)

    def _residual(self, z, eta):
        mu_min, M, sigma = z
        mu_max = self.partner(mu_min, M, sigma)
        orb = self.orbit(mu_min, mu_max, M, sigma, margins=False)
        orb.eta = self.amplitude(orb)
        r = np.array([orb.period - 1.0, orb.rotation, orb.eta - eta])
        return r, orb

    def solve(self, eta, guess, max_iter=30, *, sigma=None):
        """Equilibrium of amplitude ``eta`` (or of imbalance ``sigma``) by Newton's method.

        The second turning point follows from (C).  At a prescribed amplitude
        the unknowns are ``(mu_min, M, sigma)`` and the three equations
        ``T = 1``, ``oint theta' dx = 0`` and ``eta(orbit) = eta``; with
        ``eta=None`` and a prescribed ``sigma`` the unknowns are ``(mu_min, M)``
        and the equations ``T = 1``, ``oint theta' dx = 0`` (the amplitude is
        then an output: this parametrisation passes folds of the branch in eta).

        Newton runs in one of two charts: ``(mu_min, M - M0(sigma), sigma)``
        (:meth:`_unknown_scales`), or, where the orbit passes a uniform state,
        ``(log of the level gap, M, sigma)`` (:meth:`_saddle_chart`; levels in
        extended precision).  The iteration is the library's one Newton
        (:func:`galerkin_rod.newton.newton`, :data:`FIRST_INTEGRAL_POLICY`): a
        difference Jacobian (kept from this rod's last solve while it fits),
        Broyden chord steps, plain Newton steps (the residual has a noise floor),
        halving where a step has no orbit; converged at the noise floor
        (:data:`FIRST_INTEGRAL_FLOOR`, :attr:`SADDLE_RESIDUAL` in the saddle
        chart) and polished while the steps halve the residual.  The converged
        orbit records ``extra["log_gap"]`` in the saddle chart, and in both
        ``extra["sigma_floor"]`` (the sigma part of the step still to go,
        ``J^-1 r``) and ``extra["last_sigma_step"]`` (of the last step taken).

        Parameters
        ----------
        eta : float or None
            Target amplitude; the Z2 symmetry maps eta to -eta, and this
            solver parametrises the branch with eta > 0.
        guess : sequence of 3 or 4 floats
            ``(mu_min, M, sigma)``, e.g. from :meth:`guess_from_fields` or
            :meth:`guess_small_amplitude`, or ``(mu_min, M, sigma, log_gap)``
            from an orbit of the saddle chart.  With ``sigma`` prescribed the
            guess keeps its offset ``M - M0`` from the straight state.
        sigma : float, optional
            Prescribed imbalance instead of an amplitude.

        Returns
        -------
        Orbit
            Converged orbit (``period = 1``, ``rotation = 0``).

        Raises
        ------
        FirstIntegralError
            When Newton does not converge, or reaches an orbit on which strong
            ellipticity fails; no unconverged orbit is returned.
        """
        guess = tuple(float(g) for g in guess)
        if len(guess) not in (3, 4):
            raise ValueError(f"guess = {guess!r}: expected (mu_min, M, sigma[, log_gap])")
        if sigma is not None:
            if eta is not None:
                raise ValueError(f"eta = {eta!r} and sigma = {sigma!r}: prescribe one of them")
            sigma = check_scalar("sigma", sigma)
            # the guess keeps its offset from the straight state, M - M0(sigma) (at gamma = 1e4 a
            # guess with the old M at the new sigma lies far off the branch)
            guess = (guess[0], guess[1] + self._M0(sigma) - self._M0(guess[2]), sigma) + guess[3:]
        # the unknowns: the turning point mu_min, or near a uniform state the log of the level
        # gap (see _SaddleChart), then M and sigma
        # the pointwise Newton of orbit() follows the branch of the level set nearest to its
        # start, v of the last evaluated orbit: start every solve from the last *accepted* one,
        # never from an iterate of a failed solve (which may lie on a spurious branch);
        # the same for the partner and the uniform state the searches start from
        if self._v_good is not None:
            self._v_last, self._delta_last, self._partner_last, self._saddle_last = self._v_good
        chart = self._saddle_chart(guess)
        if chart is None:              # (mu_min, M - M0(sigma), sigma): see _unknown_scales
            z3 = np.array([guess[0], guess[1] - self._M0(guess[2]), guess[2]])
            to_turning, scales3 = self._from_offset, self._unknown_scales
        else:
            z3 = np.array([chart.log_gap, *guess[1:3]])
            to_turning, scales3 = chart.turning, chart.scales
        if sigma is None:
            eta = float(_check_positive_etas([eta])[0])
            where = f"eta = {eta!r}"
            z = z3

            def residual(y):
                return self._residual(to_turning(y), eta)

            scales = scales3
        else:
            where = f"sigma = {sigma!r}"
            z = z3[:2]

            def residual(y):
                r, orb = self._residual(to_turning(np.append(y, sigma)), 0.0)
                return r[:2], orb

            def scales(y):
                return scales3(np.append(y, sigma))[:2]
        k = z.size
        if chart is not None and self._jacobian_chart != "saddle" or (
                chart is None and self._jacobian_chart != "turning"):
            self._jacobian_last = None
        self._jacobian_chart = "turning" if chart is None else "saddle"
        # levels in extended precision near a uniform state, and for thin orbits (at gamma =
        # 1e4 the orbit spans 1e-5 of mu0: H varies over it in its sixth digit)
        self.extended = chart is not None or abs(self.mu0 - guess[0]) < THIN_ORBIT * self.mu0
        # the one Newton of the library (galerkin_rod.newton): a difference Jacobian (kept from
        # the last solve of this rod while it fits), Broyden chord steps while each halves the
        # residual, a fresh Jacobian when one does not, plain Newton steps with it (kept for the
        # next step), halving of a step whose orbit does not exist (a domain error), and
        # polishing at the residual's noise floor (the orbit quadratures' rounding:
        # FIRST_INTEGRAL_FLOOR, SADDLE_RESIDUAL in the saddle chart), which is the tolerance
        floor = FIRST_INTEGRAL_FLOOR if chart is None else self.SADDLE_RESIDUAL
        orbits = {}

        def evaluate(y):
            # (residual, orbit) at y, remembered for the few last points: the difference
            # Jacobian starts from the residual Newton evaluated there, and the converged
            # orbit is the last one evaluated at its point
            key = y.tobytes()
            if key not in orbits:
                if len(orbits) > 8:
                    orbits.clear()
                try:
                    orbits[key] = residual(y)
                except FirstIntegralError as exc:
                    raise ValueError(str(exc)) from None      # newton's domain error: halve
            return orbits[key]

        kept = [self._jacobian_last if (self._jacobian_last is not None
                                        and self._jacobian_last.shape == (k, k)) else None]
        last_J, kept_used = [None], kept[0] is not None

        def jacobian(y):
            J = kept[0]
            kept[0] = None                   # the kept one serves the first step only
            if J is None:
                r0 = evaluate(y)[0]
                try:              # (its steps back off where a forward step has no orbit)
                    J = self._fd_jacobian(residual, y, r0, scales)
                except FirstIntegralError as exc:
                    raise ValueError(str(exc)) from None      # newton's domain error
            last_J[0] = J
            return J

        steps = []

        def run():
            steps.clear()
            return newton(lambda y: evaluate(y)[0], jacobian, z, floor, max_iter,
                          policy=FIRST_INTEGRAL_POLICY, solver=BROYDEN, on_step=steps.append)

        z_out, status, reason, iters, res = run()
        if z_out is None and kept_used:
            # the Jacobian kept from another solve (or quadrature) may be what failed: once more
            # from the start with a difference Jacobian of this one
            z_out, status, reason, iters2, res = run()
            iters += iters2
        if z_out is None:
            self._jacobian_last = None
            raise FirstIntegralError(f"Newton on the first integrals did not converge at {where} "
                                     f"({status}: {reason})")
        z = z_out
        r, orb = evaluate(z)
        J = last_J[0]
        self.add_margins(orb)
        if not orb.legendre_margin > 0:
            # the level set was followed across det L = 0 between nodes: not a smooth
            # orbit (no equilibrium of the continuum problem), whatever the residual
            self._jacobian_last = None
            raise FirstIntegralError(
                f"Newton on the first integrals reached an orbit at {where} on which "
                f"strong ellipticity fails (Legendre margin {orb.legendre_margin:.3g}): "
                "not a smooth equilibrium")
        self._jacobian_last = J
        self._v_good = (orb.extra["v"].copy(), 0.5 * (orb.mu_max - orb.mu_min),
                        orb.mu_max, self._saddle_last)
        if chart is not None:
            orb.extra["log_gap"] = float(z[0])
        # the Newton floor: the step still to go, J^-1 r (in the solver's unknowns); with eta
        # prescribed its last entry bounds the error of sigma
        try:
            nxt = np.linalg.solve(J, -r) if J is not None else np.full(k, np.nan)
        except np.linalg.LinAlgError:
            nxt = np.full(k, np.nan)
        last = steps[-1] if steps else nxt
        orb.extra["next_step"] = nxt
        orb.extra["sigma_floor"] = abs(float(nxt[2])) if k > 2 else 0.0
        orb.extra["last_sigma_step"] = abs(float(last[2])) if k > 2 else 0.0
        orb.extra["iterations"] = iters
        orb.extra["residual"] = r
        orb.extra["last_step"] = float(np.max(np.abs(last) / scales(z)))
        return orb

    #: A level within this fraction of the orbit's depth from a uniform state's level is
    #: solved for in the saddle chart (:meth:`_saddle_chart`).
    SADDLE_CHART_GAP = 1e-2
    #: Residual (period, rotation, amplitude) accepted in the saddle chart: there the orbit
    #: dwells at the uniform state and its quadratures carry the rounding of the level
    #: differences (extended precision, ~1e-19 of the level) amplified by the dwell time.
    SADDLE_RESIDUAL = 1e-6

    def _saddle_chart(self, guess):
        """The saddle chart for ``guess = (mu_min, M, sigma[, log_gap])``, or None.

        Beyond the partner of ``mu_min`` the level function ``C(m)`` along
        ``p = 0`` may have a second stationary point ``m_s`` (a uniform state,
        a saddle of the level function; the orbits of the small-gamma case of
        issue 10 pass it at gaps of 1e-11..1e-8).  The period then depends on
        the level gap ``g = s (C(mu_min) - C(m_s))`` like ``-log g``
        (``s`` the sign of ``dC/dm`` at ``mu_min``), and ``mu_min`` is a bad
        unknown: a difference step moves the level past the saddle.  The chart
        uses ``log g`` instead (the period is nearly linear in it), with ``M``
        and ``sigma``; it is used when ``g`` is below :attr:`SADDLE_CHART_GAP`
        times the orbit's depth ``|C(centre) - C(mu_min)|``, or when the guess
        carries ``log_gap`` (from earlier orbits in this chart).
        """
        mu_min, M, sigma = guess[:3]
        log_gap = guess[3] if len(guess) > 3 else None
        try:
            centre, partner = self._first_return(mu_min, M, sigma)
        except FirstIntegralError:
            if log_gap is None:
                return None
            centre = partner = None
        tq = self._turning_q_and_partials
        s0 = tq(mu_min, M, sigma)[2]
        s = math.copysign(1.0, s0)
        if partner is not None:
            ms = self._uniform_state_beyond(centre, partner, M, sigma, s)
            if ms is None:
                return None
            tv = self.turning_value
            C0, Cc, Cs = tv(mu_min, M, sigma), tv(centre, M, sigma), tv(ms, M, sigma)
            gap = float(s * (C0 - Cs))
            if log_gap is None:
                if not (0 < gap < self.SADDLE_CHART_GAP * abs(float(Cc - C0))):
                    return None
                log_gap = math.log(gap)
            self._saddle_last = ms
        elif self._saddle_last is None:
            return None
        return _SaddleChart(self, s, log_gap, mu_min)

    def _uniform_state_beyond(self, centre, partner, M, sigma, s):
        """The first stationary point of ``C(m)`` above ``partner`` within the orbit's size
        (where ``dC/dm`` turns back to the sign ``s`` it has at ``mu_min``), or None."""
        slope = lambda m: self._turning_q_and_partials(m, M, sigma)[2]
        reach = partner + (partner - centre)
        m, h = partner, (partner - centre) / 256.0
        while m < reach:
            if slope(m + h) * s > 0:
                return _root(slope, m, m + h)
            m, h = m + h, 1.5 * h
        return None

    def _uniform_state(self, M, sigma, start):
        """Stationary point of ``C(m)`` (``w_mu = 0`` at ``p = 0``) near ``start`` by Newton."""
        f_df = lambda m: self._turning_q_and_partials(m, M, sigma)[2:]
        x = self._newton_1d(f_df, start, 0.5 * start, 2.0 * start)
        if x is None:
            raise FirstIntegralError(f"no uniform state near mu = {start!r} for M = {M!r}, "
                                     f"sigma = {sigma!r}")
        return x

    def _M0(self, sigma):
        """``M0(sigma) = d_3 w(mu0, 0, 0; sigma)``: eq. (M) at the straight state (affine in sigma)."""
        if self._M0_affine is None:
            P0, P1 = self.w.partials_affine(self.mu0, 0.0, 0.0, ((2,),))
            self._M0_affine = (float(P0[0]), float(P1[0]))
        a, b = self._M0_affine
        return a + sigma * b

    def _from_offset(self, y):
        """``(mu_min, M, sigma)`` from the unknowns ``(mu_min, M - M0(sigma), sigma)``."""
        return np.array([y[0], y[1] + self._M0(y[2]), y[2]])

    def _unknown_scales(self, y):
        """Scales of the unknowns ``(mu_min, m = M - M0(sigma)[, sigma])`` for steps and
        difference quotients.

        ``mu_min`` is measured against the size of the orbit, ``mu0 - mu_min``
        (at gamma = 1e4, mu0 = 47 while the orbit spans 1e-3), ``m`` and
        ``sigma`` against their magnitudes (at least 1e-3).  Measuring M from
        the straight state's value is what makes large gamma solvable: at gamma = 1e4, M = 1019 and M0 differ in the
        fifth digit, and at fixed M a relative step of 1e-6 in M or in sigma
        moves the period by 3 %.
        """
        out = [max(abs(self.mu0 - y[0]), 1e-6 * self.mu0), max(abs(y[1]), 1e-3)]
        out += [max(abs(v), 1e-3) for v in y[2:]]
        return np.array(out)

    def _fd_jacobian(self, residual, z, r, scales_of):
        """Forward-difference Jacobian of ``residual`` at ``z`` (residual ``r`` there; the
        steps are relative to ``scales_of(z)``)."""
        k = z.size
        J = np.empty((k, k))
        scales = scales_of(z)
        for j in range(k):
            # near the ellipticity limit a forward step can leave the set of smooth orbits:
            # then step backwards, then shorter
            for h in (1e-6, -1e-6, 1e-7, -1e-7):
                h *= scales[j]
                zp = z.copy()
                zp[j] += h
                try:
                    J[:, j] = (residual(zp)[0] - r) / h
                    break
                except FirstIntegralError:
                    if h < 0 and abs(h) < 1e-6 * scales[j]:
                        raise
        return J

    def guess_small_amplitude(self, eta, beta2=0.0):
        """Guess ``(mu_min, M, sigma)`` from the critical mode: xi ~ eta sin 2 pi x."""
        sigma = self.mode.sigma_c + 0.5 * beta2 * eta**2
        M = float(self.w.partial(self.mu0, 0.0, 0.0, sigma, (2,)))
        return (self.mu0 - abs(eta), M, sigma)

    def walk(self, etas, guess=None, min_step=1e-7):
        """Solve at an increasing sequence of amplitudes, each from the previous one.

        Starts from the small-amplitude guess at ``etas[0]`` unless ``guess``
        is given.  When a solve fails, intermediate amplitudes are inserted
        (the step is halved, down to ``min_step``) before giving up.

        Returns
        -------
        list of Orbit
            One per requested amplitude.

        Raises
        ------
        ValueError
            If ``etas`` is empty, not one-dimensional, or holds an amplitude
            that is not positive and finite (this route parametrises the
            branch by ``eta > 0``; the Z2 mirror image of ``eta`` is ``-eta``).
        FirstIntegralError
            If even steps of ``min_step`` fail (e.g. past the ellipticity limit).
        """
        etas = _check_positive_etas(etas)
        out = []
        g = self.guess_small_amplitude(etas[0]) if guess is None else guess
        at, inc = None, None          # last solved amplitude and the step that reached it
        for target in (float(e) for e in etas):
            e = target
            while True:
                try:
                    orb = self.solve(e, g)
                except FirstIntegralError:
                    if at is None or abs(e - at) < 2.0 * min_step:
                        raise
                    e = at + 0.5 * (e - at)           # halve the step and retry
                    continue
                g, inc, at = (orb.mu_min, orb.M, orb.sigma), (None if at is None else e - at), e
                if e == target:
                    out.append(orb)
                    break
                e = target if inc is None else (min(target, at + 2.0 * inc) if target > at
                                                else max(target, at + 2.0 * inc))
        return out

    def last_solvable(self, eta_lo, eta_hi, guess=None, xtol=1e-9):
        """The largest amplitude in [eta_lo, eta_hi] reachable by a march (bisection on existence).

        Returns ``(eta, orbit)``; beyond it Newton finds no smooth orbit.
        """
        orb = self.walk([eta_lo], guess)[-1]
        lo, hi = eta_lo, eta_hi
        while hi - lo > xtol:
            mid = 0.5 * (lo + hi)
            try:
                o = self.solve(mid, (orb.mu_min, orb.M, orb.sigma))
                ok = o.legendre_margin > 0
            except FirstIntegralError:
                ok = False
            if ok:
                lo, orb = mid, o
            else:
                hi = mid
        return lo, orb

    # -- the saddle of the level function (the end of the smooth branch) ------------------
    def level_gradient(self, mu, p, M, sigma):
        """``(H_mu, -H_p / p)`` of the level function ``H = w - p w_p - M q`` of eq. (C).

        With ``q(mu, p)`` from eq. (M) (``q_mu = -w_qmu / w_qq``, ``q_p = -w_qp /
        w_qq``): ``H_mu = w_mu - p (w_pmu - w_pq w_qmu / w_qq)`` and ``-H_p / p =
        det L / w_qq``; both vanish at a saddle of H off the axis p = 0.
        """
        q = self._q_of(np.array(mu, float), np.array(p, float), M, sigma)      # eq. (M)
        d1, d12, d23, d13, d33, d22 = self.w.partials(mu, p, q, sigma, _SADDLE_PARTIALS)
        return np.array([float(d1 - p * (d12 - d23 * d13 / d33)), float(d22 - d23 ** 2 / d33)])

    def saddle(self, M, sigma, start):
        """The saddle ``(mu*, p*)`` of H near ``start`` and its level ``H*`` (2-D Newton).

        Raises
        ------
        FirstIntegralError
            If Newton does not converge.
        """
        z = np.array(start, float)
        for _ in range(50):
            F = self.level_gradient(*z, M, sigma)
            J = np.empty((2, 2))
            for k in range(2):
                h = 1e-6 * max(abs(z[k]), 1e-3)
                zp, zm = z.copy(), z.copy()
                zp[k] += h
                zm[k] -= h
                J[:, k] = (self.level_gradient(*zp, M, sigma) - self.level_gradient(*zm, M, sigma)) / (2 * h)
            dz = np.linalg.solve(J, -F)
            z = z + dz
            if np.max(np.abs(dz) / np.abs(z)) < 1e-15:
                break
        else:
            raise FirstIntegralError(f"no saddle of the level function near {start} "
                                     f"(M = {M}, sigma = {sigma})")
        q = self._q_of(np.array(z[0]), np.array(z[1]), M, sigma)
        return z, float(self._H(z[0], z[1], q, M, sigma))                    # eq. (C)

    def level_distance(self, orb, start=None):
        """``delta = C - H*``: the orbit's level above the saddle it approaches at the end.

        The saddle is searched from ``start`` or from the orbit node of smallest
        Legendre margin; returns ``(delta, (mu*, p*))``.  ``delta`` vanishes at
        the loss of strong ellipticity and is positive on smooth orbits before it.
        """
        if start is None:
            lm = self.w.legendre_margin(orb.mu, orb.p, orb.q, orb.sigma)
            j = int(np.argmin(lm))
            start = (orb.mu[j], orb.p[j])
        z, h = self.saddle(orb.M, orb.sigma, start)
        return orb.C - h, z

    def guess_from_fields(self, mu, p, q, sigma):
        """Newton guess ``(mu_min, M, sigma)`` for :meth:`solve` from sampled fields of an equilibrium.

        E.g. the fields of a Galerkin equilibrium: ``M`` is eq. (M) and ``C``
        the left-hand side of eq. (C) averaged over the samples; ``mu_min`` is
        the turning point on that level next to the samples' minimum.  The
        level, not the sampled minimum, fixes the orbit: an orbit that passes
        close to a uniform state (a saddle of the level function) has a period
        that depends on its level logarithmically, and the sampled minimum
        misses the turning point by the sampling distance.
        """
        mu, p, q = (np.asarray(a, dtype=float) for a in (mu, p, q))
        M = float(np.mean(self.w.partial(mu, p, q, sigma, (2,))))
        C = float(np.mean(self._H(mu, p, q, M, sigma)))
        m = float(np.min(mu))
        f_df = lambda x: (lambda t: (t[1] - C, t[2]))(self._turning_q_and_partials(x, M, sigma))
        span = max(float(np.max(mu)) - m, 1e-12 * abs(m))
        x = self._newton_1d(f_df, m, m - 0.25 * span, m + 0.25 * span, scale=span)
        mu_min = m if x is None else x
        self._seed_v(mu, p, mu_min, M, float(sigma))
        return (mu_min, M, float(sigma))

    def _seed_v(self, mu, p, mu_min, M, sigma):
        """Start the next solve's pointwise Newton from the samples' own ``v = p / sin(phi)``
        (interpolated onto this rod's nodes; near the turning points, where it is 0/0, from
        the rest by periodic interpolation).  Near a uniform state a constant start can land
        on another branch of the level set, one on which ellipticity fails."""
        try:
            mu_max = self.partner(mu_min, M, sigma)
        except FirstIntegralError:
            return
        n = self.n_nodes
        phi = _TWO_PI * (np.arange(n) + 0.5) / n
        mbar, delta = 0.5 * (mu_min + mu_max), 0.5 * (mu_max - mu_min)
        nodes, sin = mbar - delta * np.cos(phi), np.sin(phi)
        halves = []
        for side in (p > 0, p < 0):
            if np.count_nonzero(side) < 4:
                return
            order = np.argsort(mu[side])
            halves.append(np.interp(nodes, mu[side][order], p[side][order]))
        v = np.where(phi < np.pi, halves[0], halves[1]) / sin
        good = (np.abs(sin) > 0.3) & (v > 0)
        if np.count_nonzero(good) < n // 4:
            return
        v = np.where(good, v, np.interp(phi, phi[good], v[good], period=_TWO_PI))
        self._v_good = (v, delta, mu_max, self._saddle_last)


class _SaddleChart:
    """Unknowns ``(log g, M, sigma)`` of an orbit that passes a uniform state at level gap
    ``g`` (see :meth:`FirstIntegralRod._saddle_chart`); ``turning`` maps them back to
    ``(mu_min, M, sigma)``."""

    def __init__(self, rod, sign, log_gap, mu_min):
        self.rod, self.sign, self.log_gap, self._mu_min = rod, sign, float(log_gap), float(mu_min)

    def turning(self, y):
        """``(mu_min, M, sigma)``: the uniform state ``m_s`` by Newton from the last one, the
        level ``C(m_s) + s g``, its turning point below the centre by Newton from the last."""
        rod, (ell, M, sigma) = self.rod, y
        tq, tv = rod._turning_q_and_partials, rod.turning_value
        ms = rod._uniform_state(M, sigma, rod._saddle_last)
        if not ell < 0.0:               # a gap above 1 is no small gap (and exp would overflow)
            raise FirstIntegralError(f"log gap {ell!r}: the level is far from the uniform state")
        C0 = tv(ms, M, sigma) + self.sign * np.exp(np.longdouble(ell))
        f_df = lambda m: (float(tv(m, M, sigma) - C0), tq(m, M, sigma)[2])
        x = rod._newton_1d(f_df, self._mu_min, 0.0, ms, scale=ms - self._mu_min)
        if x is None or not f_df(x)[1] * self.sign > 0:
            raise FirstIntegralError(f"no turning point on the level at log gap {ell!r} below the "
                                     f"uniform state {ms!r} (M = {M!r}, sigma = {sigma!r})")
        rod._saddle_last, self._mu_min = ms, x
        return np.array([x, M, sigma])

    def scales(self, y):
        """Step scales: 1 for ``log g``, the magnitudes (at least 1e-3) of M and sigma."""
        return np.array([1.0] + [max(abs(v), 1e-3) for v in y[1:]])


def _is_quadratic_in_q(w, mu0, params):
    """Whether the density is a polynomial of degree <= 2 in q (w_qqq = 0): checked on a
    spread of points, exactly (the truncated surface: w_qqq is an empty sum)."""
    mu = mu0 * np.array([0.5, 0.9, 1.0, 1.3, 2.0])
    p = np.array([-1.0, 0.3, 0.0, 2.0, 0.7])
    q = np.array([0.2, -3.0, 1.0, 0.5, -0.1]) / max(params.eps, 1e-3)
    return bool(np.all(w.partials(mu, p, q, 0.3, ((2, 2, 2),)) == 0.0))


def _root(f, a, b):
    """:func:`galerkin_rod.extrema.bracketed_root` of ``f`` in ``[a, b]``; FirstIntegralError
    where ``f`` does not change sign there (e.g. a level at the rounding distance of the orbit
    centre)."""
    try:
        return bracketed_root(f, a, b, xtol=1e-15, rtol=1e-15)
    except ValueError as exc:
        raise FirstIntegralError(f"the level function: {exc}") from None


def _antiderivative(f, dphi):
    """Mean and Fourier coefficients of the periodic part of the antiderivative of f."""
    n = f.size
    F = np.fft.rfft(f)
    k = np.arange(F.size)
    G = np.zeros_like(F)
    G[1:] = F[1:] / (1j * k[1:] * (_TWO_PI / (n * dphi)))
    if n % 2 == 0:
        G[-1] = 0.0
    return F[0].real / n, G


def _spectral_cumint(f, dphi):
    """Cumulative integral of periodic samples f at (j + 1/2) dphi (mean part linear, rest by FFT)."""
    mean, G = _antiderivative(f, dphi)
    phi = dphi * (np.arange(f.size) + 0.5)
    return mean * phi + np.fft.irfft(G, f.size)


def _spectral_eval(f, dphi, phi0):
    """Value at phi0 of the cumulative integral represented by _spectral_cumint."""
    n = f.size
    mean, G = _antiderivative(f, dphi)
    k = np.arange(G.size)
    # the samples sit at phi_j = (j + 1/2) dphi: shift the phase accordingly
    t = phi0 - 0.5 * dphi
    coef = G / n
    coef[1:] *= 2.0
    if n % 2 == 0:
        coef[-1] /= 2.0
    val = np.real(np.sum(coef * np.exp(1j * k * t * (_TWO_PI / (n * dphi)))))
    return mean * phi0 + val


#: Extended-precision steps of the pointwise Newton of :meth:`FirstIntegralRod.orbit` after the
#: double-precision ones (from a step of 1e-4, quadratic convergence needs 2-4; a level set
#: without a smooth branch used to run all 60 iterations, 30 ms, at every failed march target).
EXTENDED_STEPS = 10


#: Residual (period, rotation, amplitude) at which the first-integral Newton is converged in the
#: turning-point chart (then polished while each step halves it): the orbit quadratures' noise
#: floor is 1e-12..1e-11.
FIRST_INTEGRAL_FLOOR = 1e-9
#: How :func:`galerkin_rod.newton.solve` iterates on the first integrals: chord steps (a
#: difference Jacobian costs three orbits) with Broyden's update, polished at the noise floor.
FIRST_INTEGRAL_POLICY = Policy(chord=True, monotone=False, max_halvings=12, stall_iter=8,
                               polish_steps=4, accept_stalled=False)


def _sparse_rows(C):
    """Per row of ``C``: the ``(column, coefficient)`` pairs of its non-zero entries, the
    coefficients in extended precision (for :func:`_sparse_row_sum`)."""
    return [[(int(j), np.longdouble(C[i, j])) for j in np.flatnonzero(C[i])] for i in range(C.shape[0])]


def _sparse_row_sum(terms, table):
    """``sum_j c_j table[j]`` over the ``(j, c_j)`` of one row of :func:`_sparse_rows` (the
    scalar 0 for an empty row)."""
    out = np.longdouble(0.0)
    for j, c in terms:
        out = out + c * table[j]
    return out


def _trig_interp(samples, phi):
    """Trigonometric interpolant of periodic samples at (j + 1/2) 2 pi / n, evaluated at phi."""
    n = samples.size
    F = np.fft.rfft(samples) / n
    k = np.arange(F.size)
    w = np.full(F.size, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    t = np.asarray(phi)[..., None] - np.pi / n
    return np.real(np.sum(w * F * np.exp(1j * k * t), axis=-1))


@dataclass(frozen=True)
class ContinuumEvent:
    """An event located on the continuum branch by the first-integral route.

    ``error`` is an estimate of the error in ``eta`` and ``sigma_error`` of
    the error in ``sigma`` (differences between two node counts and between
    extrapolation fits, plus the bracketing width).
    """

    kind: str
    eta: float
    sigma: float
    error: float
    message: str
    sigma_error: float = math.nan


def _locate_crease(rod, eta_lo, eta_hi, guess, xtol):
    cache = {}

    def margin(eta):
        nonlocal guess
        orb = rod.solve(eta, guess)
        guess = (orb.mu_min, orb.M, orb.sigma)
        cache[eta] = orb
        return orb.crease_margin

    from scipy.optimize import brentq     # a validation locator: not on the branch's path
    eta = brentq(margin, eta_lo, eta_hi, xtol=xtol, rtol=1e-15)
    orb = cache.get(eta) or rod.solve(eta, guess)
    return eta, orb


def _walk_to(rod, eta, guess):
    """Guess ``(mu_min, M, sigma)`` at ``eta`` by a march from eta = 0.03 (or from ``guess``)."""
    if guess is not None:
        return guess
    etas = np.linspace(0.03, eta, max(2, int((eta - 0.03) / 0.01) + 2)) if eta > 0.03 else [eta]
    o = rod.walk(etas)[-1]
    return (o.mu_min, o.M, o.sigma)


def locate_crease(params, eta_lo, eta_hi, guess=None, n_nodes=(256, 512), xtol=1e-12,
                  surface="truncated"):
    """Continuum location of the first crease (a face fibre reaches zero length).

    The test function is ``min over the orbit of 1 - (eps/2) mu^2 |theta'|``
    (``det F`` on the apical or basal face, section 2.1).  It is located by
    Brent's method in eta at two node counts; their difference is the error
    estimate.
    """
    out = []
    for n in n_nodes:
        rod = FirstIntegralRod(params, surface=surface, n_nodes=n)
        out.append(_locate_crease(rod, eta_lo, eta_hi, _walk_to(rod, eta_lo, guess), xtol))
    (e1, o1), (e2, orb) = out
    return ContinuumEvent("crease", e2, float(orb.sigma), abs(e2 - e1) + xtol,
                          "a face fibre reaches zero length (det F = 0)",
                          abs(float(orb.sigma) - float(o1.sigma)) + 1e-12)


def _root_of_fit(e, y, degree, c):
    """Root nearest to the data of the degree-``degree`` fit of y(e), abscissae centred at c."""
    r = np.roots(np.polyfit(e - c, y, degree))
    r = r[np.isreal(r)].real
    return float(c + r[np.argmin(np.abs(r))]) if r.size else math.nan


def _extrapolate_limit(rod, eta_f, orb, window, n_grid):
    """eta and sigma where the Legendre margin vanishes, from orbits marched up to eta_f."""
    grid = np.linspace(eta_f - window, eta_f, n_grid)
    pts = []
    start = rod.walk([grid[0] - window], (orb.mu_min, orb.M, orb.sigma))[-1]
    g = (start.mu_min, start.M, start.sigma)
    for eta in grid[:-1]:
        try:
            o = rod.solve(float(eta), g)
        except FirstIntegralError:
            break
        g = (o.mu_min, o.M, o.sigma)
        pts.append((eta, o.legendre_margin ** 2, o.sigma))
    pts.append((eta_f, orb.legendre_margin ** 2, orb.sigma))
    e, m2, s = (np.array(v) for v in zip(*pts))
    c = e[-1]
    fits = [_root_of_fit(e[-4:], m2[-4:], 1, c), _root_of_fit(e, m2, 2, c), _root_of_fit(e, m2, 3, c)]
    est = fits[1]
    sig2 = float(np.polyval(np.polyfit(e - c, s, 2), est - c))
    sig3 = float(np.polyval(np.polyfit(e - c, s, 3), est - c))
    return est, max(abs(f - est) for f in fits), sig2, abs(sig2 - sig3)


def locate_ellipticity_limit(params, eta_lo, eta_hi, guess=None, n_nodes=(512, 1024), xtol=1e-9,
                             window=6e-5, n_grid=13, surface="truncated"):
    """Continuum end of the smooth branch, where the Legendre matrix becomes singular.

    Smooth orbits exist for eta below the limit and not above it; the
    normalised Legendre margin ``m(eta)`` (:meth:`EnergyDensity.legendre_margin`)
    vanishes like ``sqrt(eta_e - eta)`` there.  Steps:

    1. march up from ``eta_lo`` and bisect on existence to the last solvable
       amplitude ``eta_f`` (Newton stops converging a little before the limit);
    2. solve on a uniform grid of width ``window`` below ``eta_f``, marching up;
    3. fit ``m^2`` with polynomials of degree 1 (last 4 points), 2 and 3; the
       degree-2 root is the estimate, the spread of the roots its fit error;
       ``sigma`` is extrapolated with degree 2 and 3 fits of ``sigma(eta)``;
    4. repeat at two node counts; the differences enter ``error`` and
       ``sigma_error``.
    """
    results = []
    for n in n_nodes:
        rod = FirstIntegralRod(params, surface=surface, n_nodes=n)
        eta_f, orb = rod.last_solvable(eta_lo, eta_hi, _walk_to(rod, eta_lo, guess), xtol)
        est, spread, sig, sig_spread = _extrapolate_limit(rod, eta_f, orb, window, n_grid)
        results.append((est, spread, sig, sig_spread, eta_f, orb))
    (e1, _, s1, _, _, _), (e2, spread, s2, sig_spread, eta_f, orb) = results
    eta_err = spread + abs(e2 - e1) + xtol
    slope = abs(orb.sigma - s2) / max(abs(e2 - eta_f), 1e-12)
    return ContinuumEvent(
        "ellipticity", e2, s2, eta_err,
        f"the Legendre matrix of w in (mu', theta') becomes singular; last smooth orbit at "
        f"eta = {eta_f:.10f} (sigma = {orb.sigma:.10f}, margin {orb.legendre_margin:.2e})",
        sig_spread + abs(s2 - s1) + slope * eta_err)


def _check_positive_etas(etas):
    """``etas`` as a non-empty 1-D float array of positive finite amplitudes, or ValueError."""
    a = np.asarray(etas, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"etas = {etas!r} must be a non-empty 1-D sequence of amplitudes eta > 0")
    for i, e in enumerate(a):
        if not (math.isfinite(e) and e > 0.0):
            raise ValueError(f"etas[{i}] = {float(e)!r} is outside the allowed range (0, inf): the "
                             "first-integral route parametrises the branch by eta > 0 (the "
                             "mirror image of eta is -eta: theta -> -theta)")
    return a
