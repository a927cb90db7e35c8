!----------------------------------------------------------------------
!  rod : the epithelial rod of the paper as an AUTO-07p boundary value
!        problem (IPS = 4).  Peer benchmark of galerkin_rod, not library
!        code (benchmarks/bench_peers.py drives it).
!
!  Energy density eq. (wtot), truncated surface, p = mu', q = theta':
!    w = eps (mu^-2 + mu^2 - (4 - 3 alpha)(mu^-1 + mu))
!      + eps^3/12 (mu^2 q^2 + alpha p^2 / 2)
!      + gamma (mu^-1 + sigma eps mu q / 2 + eps^2 mu p^2 / 8
!               - sigma eps^3 mu^3 q p^2 / 16)
!  Euler-Lagrange equations eq. (eq:2):  w_mu - (w_p)' = 0,  (w_q)' = 0.
!
!  First-order form, U = (mu, p, theta, M, x):
!    mu' = p
!    p'  = (w_mu - G_mu p) / G_p,  G(mu, p, M) := w_p(mu, p, q(mu, p, M))
!    theta' = q(mu, p, M),  q solved from w_q(mu, p, q) = M (linear in q)
!    M'  = 0          (M is the first integral of eq. (M))
!    x'  = 1          (AUTO passes no coordinate to ICND)
!  G_p = w_pp + w_pq q_p = det L / w_qq (L the Legendre matrix): the
!  system is singular where ellipticity is lost, which is where AUTO
!  stops ("MX") on the folded branch.
!
!  Boundary conditions (section "The boundary value problem"):
!    mu = mu0, theta = 0 at x = 0, 1;  x(0) = 0.
!  Integral condition: the Lyapunov-Schmidt amplitude of eq. (decomp),
!    eta <u_c, u_c> = int_0^1 (mu - mu0) sin(2 pi x)
!                            + theta kappa (1 - cos(2 pi x)) dx,
!  u_c of eq. (Nuc), <u_c, u_c> = 1/2 + 3 kappa^2 / 2.
!  NDIM = 5, NBC = 5, NINT = 1: two free parameters, sigma and eta,
!  so user points (UZR) can be placed at amplitudes eta.
!
!  PAR(1) sigma, PAR(2) eta, PAR(3) eps, PAR(4) alpha, PAR(5) gamma,
!  PAR(6) mu0 (root of eq. (mu0)), PAR(7) kappa (eq. (K)).  STPNT has the
!  canonical case; the driver overrides PAR(3:7) and U(1), U(4) for others.
!----------------------------------------------------------------------

SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, IJAC, ICP(*)
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,*), DFDP(NDIM,*)
  DOUBLE PRECISION mu, p, bm, s, e, a, g, A4, q, q_mu, q_p
  DOUBLE PRECISION w_mu, w_pp, w_pq, w_pmu

  mu = U(1); p = U(2); bm = U(4)
  s = PAR(1); e = PAR(3); a = PAR(4); g = PAR(5)
  A4 = 4d0 - 3d0*a
  ! theta' from w_q = eps^3 mu^2 q / 6 + gamma sigma eps mu / 2
  !                   - gamma sigma eps^3 mu^3 p^2 / 16 = M   (eq. (M))
  q = 6d0/e**3*(bm/mu**2 - g*s*e/(2d0*mu) + g*s*e**3*mu*p**2/16d0)
  q_mu = 6d0/e**3*(-2d0*bm/mu**3 + g*s*e/(2d0*mu**2) + g*s*e**3*p**2/16d0)
  q_p = 0.75d0*g*s*mu*p
  w_mu = e*(-2d0/mu**3 + 2d0*mu - A4*(1d0 - 1d0/mu**2)) + e**3*mu*q**2/6d0 &
       + g*(-1d0/mu**2 + s*e*q/2d0 + e**2*p**2/8d0 - 3d0*s*e**3*mu**2*q*p**2/16d0)
  w_pp = a*e**3/12d0 + g*e**2*mu/4d0 - g*s*e**3*mu**3*q/8d0
  w_pq = -g*s*e**3*mu**3*p/8d0
  w_pmu = g*e**2*p/4d0 - 3d0*g*s*e**3*mu**2*q*p/8d0
  F(1) = p
  F(2) = (w_mu - (w_pmu + w_pq*q_mu)*p)/(w_pp + w_pq*q_p)
  F(3) = q
  F(4) = 0d0
  F(5) = 1d0
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  ! Trivial branch (section "The uniformly straight configuration"):
  ! mu = mu0, theta = 0, M = w_q(mu0, 0, 0) = gamma sigma eps mu0 / 2.
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  PAR(1) = 0.2d0                      ! sigma, below sigma_c = 0.2707
  PAR(2) = 0d0                        ! eta
  PAR(3) = 0.1d0; PAR(4) = 0.2d0; PAR(5) = 5d0
  PAR(6) = 3.5603078211511634d0       ! mu0 (canonical case)
  PAR(7) = -5.098269289507142d0       ! kappa (canonical case)
  U(1) = PAR(6); U(2) = 0d0; U(3) = 0d0
  U(4) = PAR(5)*PAR(1)*PAR(3)*PAR(6)/2d0
  U(5) = T
END SUBROUTINE STPNT

SUBROUTINE BCND(NDIM,PAR,ICP,NBC,U0,U1,FB,IJAC,DBC)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), NBC, IJAC
  DOUBLE PRECISION, INTENT(IN) :: PAR(*), U0(NDIM), U1(NDIM)
  DOUBLE PRECISION, INTENT(OUT) :: FB(NBC)
  DOUBLE PRECISION, INTENT(INOUT) :: DBC(NBC,*)
  FB(1) = U0(1) - PAR(6)
  FB(2) = U1(1) - PAR(6)
  FB(3) = U0(3)
  FB(4) = U1(3)
  FB(5) = U0(5)
END SUBROUTINE BCND

SUBROUTINE ICND(NDIM,PAR,ICP,NINT,U,UOLD,UDOT,UPOLD,FI,IJAC,DINT)
  ! eta <u_c, u_c> = <u, u_c>,  eq. (decomp) with u_c of eq. (Nuc)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), NINT, IJAC
  DOUBLE PRECISION, INTENT(IN) :: PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), UOLD(NDIM), UDOT(NDIM), UPOLD(NDIM)
  DOUBLE PRECISION, INTENT(OUT) :: FI(NINT)
  DOUBLE PRECISION, INTENT(INOUT) :: DINT(NINT,*)
  DOUBLE PRECISION tpx, k
  tpx = 8d0*ATAN(1d0)*U(5)
  k = PAR(7)
  FI(1) = (U(1) - PAR(6))*SIN(tpx) + U(3)*k*(1d0 - COS(tpx)) &
        - PAR(2)*(0.5d0 + 1.5d0*k**2)
END SUBROUTINE ICND

SUBROUTINE FOPT
END SUBROUTINE FOPT

SUBROUTINE PVLS
END SUBROUTINE PVLS
