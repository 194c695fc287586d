"""Parsing and derivation have budgets (issue 28): a medium's text is limited in size, nesting and exponents, its
numbers in magnitude, and every SymPy step it drives in time; each bad input is a one-line ValueError (the CLI's
exit 2) that names what to change.

Measured before: the symbolic bombs hung (``sin(`` x45: > 200 s; ``tanh(sinh(`` x12: > 90 s; |u|**(2 + 1/999999):
> 90 s in the leading-order laws), and ``cosh(1000)*u**6``, ``|u|**2.0000000001``, ``u**4*log|u|`` were internal
errors (exit 70); ``1e101*u**4/4`` passed the parser; ``medium=['quartic']`` raised TypeError (unhashable).
"""
import signal
import threading
import time

import pytest
import sympy as sp

import mtlib
from mtlib.interfaces import cli
from mtlib.model import MEDIA, parse, u
from mtlib.model import expression as E
from mtlib.model.medium import COEFFICIENT_MAGNITUDE
from mtlib.model.params import MAGNITUDE

SIN_BOMB = "sin(" * 45 + "u" + ")" * 45 + "**2/2 + u**4/4"
TANH_BOMB = "tanh(sinh(" * 12 + "u" + "))" * 12 + "**2/2 + u**4/4"

#: the measured failures: medium -> a word of its refusal
BAD = {
    SIN_BOMB: "nested at most 6",
    TANH_BOMB: "nested at most 6",
    "u**2/2 + Abs(u)**(2+1/999999)": "denominator 999999",
    "u**2/2 + u**4/4 + cosh(1000)*u**6": "cosh(1000) (about 1e434)",
    "u**2/2 + Abs(u)**2.0000000001": "+1.0e-10 from the integer 2",
    "u**2/2 + u**4*log(Abs(u))": "not a power",
    "1e101*u**4/4": "between 1e-100 and 1e100",
    "u**2/2 + 1e101*u**4/4": "between 1e-100 and 1e100",
}


def _one_line_refusal(call, word, seconds=5.0):
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as exc:
        call()
    message = str(exc.value)
    assert time.perf_counter() - t0 < seconds, (word, time.perf_counter() - t0)
    assert "\n" not in message and word in message and "allowed" in message, message
    return message


@pytest.mark.parametrize("text", sorted(BAD))
def test_each_measured_failure_is_a_fast_one_line_refusal_in_solve(text):
    _one_line_refusal(lambda: mtlib.solve(phi=2.5, eps=0.1, medium=text), BAD[text])


@pytest.mark.parametrize("text", sorted(BAD))
def test_each_measured_failure_exits_2_in_solve_and_derive(text, capsys):
    for argv in (["solve", "--phi", "2.5", "--eps", "0.1", "--medium", text, "--json"], ["derive", "--medium", text]):
        t0 = time.perf_counter()
        assert cli.main(argv) == 2, argv
        assert time.perf_counter() - t0 < 5.0, argv
        out = capsys.readouterr()
        assert out.out == "" and out.err.count("\n") == 1 and out.err.startswith("mtlib: error:"), out
        assert BAD[text] in out.err, out.err


def test_a_medium_that_is_not_a_string_is_a_value_error():
    _one_line_refusal(lambda: mtlib.solve(phi=2.5, eps=0.1, medium=["quartic"]), "must be a string")
    _one_line_refusal(lambda: parse({"quartic": 1}), "not dict")


# --- the parser's limits ------------------------------------------------------------------------

@pytest.mark.parametrize("text, word", [
    ("*".join(["(u+u+u+u+u+u+u+u)"] * 25), "at most 200"),      # 399 nodes in 449 characters
    ("exp(" * 7 + "u" + ")" * 7, "nested at most 6"),            # function calls
    ("u**(1/1001)", "q <= 1000"), ("u**2.37001", "denominator 100000"),
    ("u**0.30000000000000004", "denominator"),                   # a float SymPy keeps as 3/10 + 4e-17
    ("exp(1000)*u", "about 1e434"), ("exp(-1000)*u", "about 1e-434"), ("cosh(100)**10*u", "about 1e431"),
    ("(-1)**(1/3)*u", "complex"),
])
def test_the_parser_refuses_beyond_its_limits_saying_the_limit(text, word):
    _one_line_refusal(lambda: E.parse_expression(text), word, seconds=1.0)


def test_the_limits_hold_what_the_gallery_and_the_tests_need_with_a_margin():
    exp6 = "exp(" * 6 + "u" + ")" * 6
    assert E.parse_expression(exp6) == sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(u))))))
    assert E.parse_expression("u**(5/2) + u**2.37 + u**(1/1000)") == u**sp.Rational(5, 2) + u**sp.Float("2.37") + \
        u**sp.Rational(1, 1000)
    assert E.parse_expression("*".join(["(u+u+u+u+u+u+u+u)"] * 12)) == 8**12 * u**12  # 191 nodes
    assert E.parse_expression("cosh(300)*u") == sp.cosh(300) * u  # 1e130: within a generic expression's 1e300
    for name, m in MEDIA.items():
        assert parse(str(m.expression)).expression == m.expression, name
    from test_media_gallery import GALLERY

    for text, _ in GALLERY.values():
        parse(text)


@pytest.mark.parametrize("text", ["u**2/2 + 1e-101*u**4", "u**2/2 + cosh(300)*u**6", "u**2/2 + 2e100*u**6/2"])
def test_a_mediums_numbers_are_held_to_the_parameters_bounds(text):
    assert COEFFICIENT_MAGNITUDE == MAGNITUDE == 1e100
    _one_line_refusal(lambda: parse(text), "between 1e-100 and 1e100")


def test_a_medium_just_inside_the_bounds_parses():
    assert parse("u**2/2 + 1e100*u**6/6 + 1e-100*u**8").parameters == ()


# --- near-quadratic media: refused for a solve, their laws derived ------------------------------

def test_a_first_power_too_close_to_quadratic_is_refused_for_a_solve_and_derived_fast(capsys):
    text = "u**2/2 + Abs(u)**2.001"  # measured: ZeroDivisionError (exit 70) in the adiabatic table
    _one_line_refusal(lambda: mtlib.solve(phi=2.5, eps=0.1, medium=text), "p >= 2.01")
    t0 = time.perf_counter()
    assert cli.main(["derive", "--medium", text]) == 0
    assert time.perf_counter() - t0 < 5.0
    assert "beta = 2000" in capsys.readouterr().out


def test_the_amplitude_law_of_a_large_power_is_not_expanded():
    from mtlib.symbolic.averaged import leading_laws

    t0 = time.perf_counter()
    laws = leading_laws(1, sp.Rational(201, 100))  # measured: 9 s, simplifying the 100th power of gamma functions
    assert time.perf_counter() - t0 < 3.0
    assert laws["exponent"] == 100 and laws["tail"] == "algebraic"
    assert laws["amplitude"].subs(mtlib.model.phi, 2).equals(0)


# --- the time budget ----------------------------------------------------------------------------

SLOW = "tanh(sinh(tanh(sinh(u))))**2/2 + u**4/4"  # within the parser's limits; measured 2-4 s per series


@pytest.fixture(autouse=True)
def _forget_refusals():
    """A step that ran out of time is refused at once next time in the process: forget those of these tests."""
    yield
    from mtlib.model import medium
    from mtlib.symbolic import averaged

    for module, name in ((medium, "_leading_term"), (medium, "_singular_strain"), (medium, "_parse"),
                         (averaged, "_averaged_medium"), (averaged, "_averaged_kernel")):
        clear = getattr(getattr(module, name, None), "cache_clear", None)
        if clear is not None:
            clear()


def test_a_step_beyond_its_budget_is_refused_naming_the_step(monkeypatch):
    monkeypatch.setattr(E, "STEP_SECONDS", 0.3)
    message = _one_line_refusal(lambda: parse(SLOW), "did not finish in 0.3 s", seconds=3.0)
    assert "normalisation check" in message and "simplify the expression" in message
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0) and signal.getsignal(signal.SIGALRM) == signal.SIG_DFL


@pytest.mark.slow
def test_the_leading_term_and_derive_are_budgeted(monkeypatch, capsys):
    from mtlib.model.medium import first_term

    monkeypatch.setattr(E, "STEP_SECONDS", 0.3)
    W = E.parse_expression(SLOW)
    _one_line_refusal(lambda: first_term(W, SLOW), "leading term", seconds=3.0)
    monkeypatch.setattr(E, "STEP_SECONDS", 30.0)
    medium = parse(SLOW)
    monkeypatch.setattr(E, "STEP_SECONDS", 0.3)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="did not finish in 0.3 s"):
        mtlib.model.Params(phi=2.5, eps=0.1, medium=SLOW).eta_effective
    with pytest.raises(ValueError, match="did not finish in 0.3 s"):  # remembered: refused at once
        medium.leading_term(mtlib.model.Params(phi=2.5, eps=0.1, medium=SLOW))
    assert time.perf_counter() - t0 < 3.0
    capsys.readouterr()
    assert cli.main(["derive", "--medium", SLOW]) == 2  # its symbolic first term: not taken for "no closed form"
    err = capsys.readouterr().err
    assert "did not finish in 0.3 s" in err and err.count("\n") == 1, err


def test_a_budget_inside_a_budget_names_the_inner_step_and_leaves_no_alarm():
    with pytest.raises(E.BudgetError, match="^the medium's inner did not finish in 0.2 s"):
        with E.time_budget("outer", 0.2):
            try:
                with E.time_budget("inner", 100):
                    while True:
                        time.sleep(0.01)
            except Exception:  # noqa: BLE001  (a fallback on the way must not swallow the alarm)
                pytest.fail("the alarm was taken for an Exception")
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0) and signal.getsignal(signal.SIGALRM) == signal.SIG_DFL
    with E.time_budget("quick", 0.2):
        pass
    time.sleep(0.3)  # no stray alarm


def test_another_alarm_and_another_thread_are_left_alone():
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda *a: fired.append(1))
    try:
        with E.time_budget("someone else's alarm", 0.05):
            time.sleep(0.15)  # not interrupted: the handler is another's
        assert signal.getsignal(signal.SIGALRM) is not signal.SIG_DFL
    finally:
        signal.signal(signal.SIGALRM, previous)
    out = []

    def worker():
        with E.time_budget("in a thread", 0.05):
            time.sleep(0.15)
        out.append(E.parse_expression("u**2/2"))

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert out == [u**2 / 2] and not fired


def test_the_variational_ansatz_energy_of_a_users_medium_is_budgeted(monkeypatch, capsys):
    # measured before: u**2/2 + u**4/4 + u**64/64 took 57 s in the closed-form ansatz integration, with no budget
    high = "u**2/2 + u**4/4 + u**62/62"  # a medium of its own here: a refusal is remembered for the process
    monkeypatch.setattr(E, "STEP_SECONDS", 0.3)
    monkeypatch.setenv("MTLIB_NO_CACHE", "1")
    message = _one_line_refusal(lambda: mtlib.solve(2.5, 0.1, 1.0, medium=high, method="variational"),
                                "did not finish in 0.3 s", seconds=5.0)
    assert "ansatz energy" in message and "method='newton'" in message
    capsys.readouterr()
    assert cli.main(["solve", "--phi", "2.5", "--eps", "0.1", "--medium", high, "--method", "variational"]) == 2
    err = capsys.readouterr().err
    assert "ansatz energy" in err and err.count("\n") == 1, err
