"""The README's tour runs as written and its quoted numbers are what the library computes."""
import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_tour_runs(tmp_path, monkeypatch):
    code = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert code, "README has no python block"
    monkeypatch.chdir(tmp_path)            # the tour saves branch.npz
    ns = {}
    exec(compile(code[0], "README.md", "exec"), ns)
    gr = ns["gr"]
    assert float(gr.mu0(0.1, 0.2, 5.0)) == pytest.approx(3.5603078211511, abs=1e-12)
    assert float(gr.sigma_c(0.1, 0.2, 5.0)) == pytest.approx(0.27069889129668, abs=1e-13)
    assert gr.pitchfork(ns["p"]).beta2 == pytest.approx(-3.41762850455, abs=1e-10)
    assert gr.pitchfork(ns["p"], printed=True).beta2 == pytest.approx(-2.91884536, abs=1e-8)
    assert [e.kind for e in ns["br"].events][:1] == ["bifurcation"]
    # the quoted continuum end (README: eta = 0.1165936 +- 1e-7, sigma = 0.2454470 +- 1e-7) and
    # the bounds of the tolerance-driven equilibria
    end = ns["end"]
    assert not end.discrete and end.kind == "stop"
    assert abs(end.eta - 0.1165936) <= end.eta_error + 5e-8 and end.eta_error < 2e-7
    assert abs(end.sigma - 0.2454470) <= end.sigma_error + 5e-8 and end.sigma_error < 2e-7
    tour = gr.equilibria(ns["p"], [0.02, 0.05, 0.1], tol=1e-8)     # as in the tour
    assert all(q.sigma_error <= 1e-8 for q in tour) and tour[0].n_modes < tour[-1].n_modes
    # one sigma: (1500 - 1000)/(1500 + 1000) = 0.2 for the canonical tissue, below sigma_c = 0.2707
    assert ns["q"] == ns["p"] and ns["sigma"] == pytest.approx(0.2, rel=1e-15)
