"""Cross-check: the modal Lyapunov-Schmidt reduction against the closed forms.

The modal route (GalerkinRod.pitchfork) uses only the discrete potential; the
closed-form route (galerkin_rod.pitchfork.pitchfork) uses the formulas of
section 4 and appendix B, corrected (printed=False) or as printed.  Agreement
of the corrected chain and disagreement of the printed one back the errata
table (docs/errata.md).
"""
import numpy as np
import pytest
from hypothesis import given

from galerkin_rod import CANONICAL
from galerkin_rod.rods import GalerkinRod
from galerkin_rod.pitchfork import pitchfork

from strategies import params as params_st


def _rel(a, b):
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@given(params_st())
def test_modal_equals_corrected_closed_form(prm):
    modal = GalerkinRod(prm).pitchfork()
    closed = pitchfork(prm)
    assert _rel(closed.beta2, modal.beta2) < 1e-9
    assert _rel(closed.Psi, modal.Psi) < 1e-9
    assert _rel(closed.Upsilon, modal.Upsilon) < 1e-9
    for name in ("sigma_c", "kappa", "f_eta_beta", "d3", "d4"):
        assert _rel(getattr(closed, name), getattr(modal, name)) < 1e-9, name


@given(params_st())
def test_printed_chain_is_wrong_where_the_errata_say(prm):
    """Printed beta''(0) and Upsilon differ from the modal truth; Psi agrees."""
    modal = GalerkinRod(prm).pitchfork()
    printed = pitchfork(prm, printed=True)
    assert _rel(printed.Psi, modal.Psi) < 1e-9                     # errata rows 15, 16: right
    assert abs(printed.Upsilon[2] + modal.Upsilon[2]) < 1e-9 * abs(modal.Upsilon[2])  # row 19: sign
    assert _rel(printed.Upsilon[0], modal.Upsilon[0]) > 1e-3        # row 17: wrong
    assert _rel(printed.beta2, modal.beta2) > 1e-3                  # rows 20-21: wrong


def test_canonical_numbers():
    modal = GalerkinRod(CANONICAL).pitchfork()
    assert modal.beta2 < 0
    assert modal.beta2 == pytest.approx(pitchfork(CANONICAL).beta2, rel=1e-12)
