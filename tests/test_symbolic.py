"""The SymPy derivation engine: closed forms against quadrature, asymptotics as exact identities."""
import sympy as sp

from mtlib import model, symbolic as S
from mtlib.model import eps, eta, phi


def test_asymptotic_results_are_the_papers_formulas():
    r = S.asymptotic_results()
    assert set(r) == {"Lambda", "psi", "phi_c", "eta_geometric"}
    Lam = r["Lambda"]
    assert sp.simplify(Lam - sp.sqrt(12 * eta / eps)) == 0
    assert sp.simplify(r["phi_c"] - (2 + 4 / Lam**2)) == 0
    assert sp.simplify(r["psi"] ** 2 - 4 * (phi - r["phi_c"]) / (3 * eta)) == 0
    assert sp.simplify(r["eta_geometric"] - (eta + r["phi_c"] / 2)) == 0
    # every value is an expression in the model's own symbols (a solver lambdifies them)
    assert set().union(*(e.free_symbols for e in r.values())) <= {phi, eps, eta}
