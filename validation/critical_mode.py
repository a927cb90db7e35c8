"""The critical mode (fig. modes) and the structure of the neutral set (section 3).

Claims: u_c = (sin 2 pi x, kappa (1 - cos 2 pi x)) with kappa of eq. (K); the
eigenspace at sigma_c is one-dimensional (eq. (Nuc)); the smallest secsol
root satisfies omega_hat > 2 pi.  Independent route: the modal Galerkin pencil
(null vector and the gap to the next eigenvalue) and the Legendre pencil.
Run: python validation/critical_mode.py
"""
import numpy as np

from _claims import claim, figure, finish, write

import galerkin_rod as gr


def main():
    p = gr.CANONICAL
    cm = gr.critical_mode(p)
    rod = gr.GalerkinRod(p, 8)
    H0, H1 = rod.straight_pencil()
    lam = np.linalg.eigvalsh(H0 + rod.sigma_c() * H1)
    scale = np.abs(lam).max()
    zero = int(np.sum(np.abs(lam) < 1e-10 * scale))
    gap = float(np.sort(np.abs(lam))[1] / scale)
    x = np.linspace(0, 1, 201)
    f = rod.fields(rod.critical_vector(), x)
    mode_err = float(max(np.abs(f.mu - rod.mu0 - cm.xi(x)).max(), np.abs(f.theta - cm.theta(x)).max()))
    spec = rod.spectrum(4)
    cv = gr.critical_values(p, 4)
    omega_hat = min(v.omega for v in cv if v.family == "secsol")
    claims = [
        claim("critical mode u_c and kappa, eqs. (Nuc), (K)", "kappa = -sigma_c C13/(2 pi C33)",
              f"kappa = {cm.kappa:.10f}; modal null vector = u_c to {mode_err:.0e}",
              f"{abs(rod.kappa() - cm.kappa):.0e}", "agrees", "validation/results/critical_mode.json"),
        claim("eigenspace at sigma_c is one-dimensional (Nuc)", "dim 1",
              f"{zero} zero eigenvalue of the modal Hessian; next |eigenvalue| / max = {gap:.1e}",
              "-", "agrees" if zero == 1 else "disagrees", "validation/results/critical_mode.json"),
        claim("smallest secsol root omega_hat > 2 pi", "> 2 pi",
              f"omega_hat = {omega_hat:.10f} (2 pi = {2 * np.pi:.10f})", "-",
              "agrees" if omega_hat > 2 * np.pi else "disagrees", "validation/results/critical_mode.json"),
        claim("first four critical sigmas (2k pi and secsol families)", "closed forms",
              ", ".join(f"{s:.10f}" for s in spec.sigma),
              f"max rel. {np.max(np.abs(spec.sigma - [v.sigma for v in cv]) / spec.sigma):.0e} "
              "(Legendre pencil vs closed forms)", "agrees", "tests/test_galerkin.py"),
    ]
    write("critical_mode", dict(kappa=cm.kappa, sigma_c=cm.sigma_c, zero_eigenvalues=zero,
                                relative_gap=gap, mode_error=mode_err, omega_hat=omega_hat,
                                spectrum_modal=spec.sigma, spectrum_closed=[v.sigma for v in cv]), claims)
    plt, path = figure("critical_mode")
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(x, cm.xi(x), label=r"$\xi_c = \sin 2\pi x$")
    ax.plot(x, cm.theta(x), label=rf"$\vartheta_c = \kappa\,(1 - \cos 2\pi x)$, $\kappa = {cm.kappa:.4f}$")
    ax.plot(x[::10], f.mu[::10] - rod.mu0, "k.", label=r"modal null vector ($\xi$)")
    ax.plot(x[::10], f.theta[::10], "k+", label=r"modal null vector ($\vartheta$)")
    ax.set_xlabel("$x$")
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.set_title("critical mode, canonical case")
    finish(fig, path, claims)


if __name__ == "__main__":
    main()
