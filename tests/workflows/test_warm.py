"""The one warm-started loop: registered warm starts from a buckled predecessor or a seed, a predictor hook and its cold
re-solve, errors recorded per point; compare.sweep and the sweep's chains run it."""
import numpy as np
import pytest

from mtlib.methods import registry
from mtlib.methods.solution import Solution
from mtlib.workflows import compare
from mtlib.workflows.sweep import solve_chain
from mtlib.workflows.warm import COLD, WARM, solve_warm


@pytest.fixture
def toy():
    """A method that records the keywords of every call; buckled (info Lambda, q) below phi = 5, raises above."""
    calls = []

    def run(params, *, tol=1e-4, **options):
        calls.append(dict(options, phi=params.phi))
        if params.phi > 5:
            raise RuntimeError("toy fails above phi = 5")
        s = Solution.straight(params, "warmtoy", np.linspace(0, 1, 5), onset_load=1.0, message="a toy")
        s.info.update(state="buckled" if params.phi > 1 else "straight", Lambda=params.phi, q=1.0)
        return s

    registry.register(registry.Method(name="warmtoy", run=run, summary="a toy method with a warm start",
                                      warm_start=lambda info: {"guess": info["Lambda"]}))
    yield calls
    registry.unregister("warmtoy")


def test_each_point_starts_from_a_buckled_predecessor(toy):
    steps = list(solve_warm("warmtoy", [dict(phi=p) for p in (0.5, 2.0, 3.0)], eps=0.1, eta=1.0))
    assert [s.start for s in steps] == [COLD, COLD, WARM] and [s.warm for s in steps] == [False, False, True]
    assert "guess" not in toy[1] and toy[2]["guess"] == 2.0
    cold = list(solve_warm("warmtoy", [dict(phi=p) for p in (2.0, 3.0)], warm_start=False, eps=0.1, eta=1.0))
    assert [s.start for s in cold] == [COLD, COLD]


def test_a_seed_starts_the_first_point_and_a_seed_without_the_fields_is_a_cold_start(toy):
    first = next(solve_warm("warmtoy", [dict(phi=2.0)], seed={"state": "buckled", "Lambda": 7.0}, eps=0.1, eta=1.0))
    assert first.start == WARM and toy[-1]["guess"] == 7.0
    bare = next(solve_warm("warmtoy", [dict(phi=2.0)], seed={"state": "buckled"}, eps=0.1, eta=1.0))
    assert bare.start == COLD and "guess" not in toy[-1]


def test_an_error_is_a_step_and_the_next_point_starts_cold(toy):
    steps = list(solve_warm("warmtoy", [dict(phi=p) for p in (2.0, 6.0, 3.0)], errors=(RuntimeError,),
                            eps=0.1, eta=1.0))
    assert steps[1].solution is None and isinstance(steps[1].error, RuntimeError) and steps[1].warm
    assert steps[2].start == COLD and steps[2].solution.params.phi == 3.0
    with pytest.raises(RuntimeError, match="toy fails"):
        list(solve_warm("warmtoy", [dict(phi=6.0)], eps=0.1, eta=1.0))


def test_a_predictor_starts_the_point_and_a_failed_prediction_is_solved_again_cold(toy):
    def predict(solved, point):
        return ({"guess": -1.0}, "my predictor") if solved else None

    steps = list(solve_warm("warmtoy", [dict(phi=p) for p in (2.0, 3.0, 0.5)], predictor=predict, eps=0.1, eta=1.0))
    assert [s.start for s in steps[:2]] == [COLD, "my predictor"] and toy[1]["guess"] == -1.0
    # the third ends straight: not the buckled branch it was predicted from, so it is solved again without the guess
    assert steps[2].start == "cold (warm start failed: ended straight)" and not steps[2].warm
    assert toy[2]["guess"] == -1.0 and "guess" not in toy[3]


def test_compare_sweep_and_the_sweeps_chains_run_the_loop(toy):
    points = [dict(phi=p) for p in (2.0, 3.0)]
    res = compare.sweep(points, ["warmtoy"], eps=0.1, eta=1.0)
    assert [s.params.phi for s in res["warmtoy"]] == [2.0, 3.0] and toy[1]["guess"] == 2.0
    chain = [dict(key=f"k{i}", index=i, params=dict(p, eps=0.1, eta=1.0)) for i, p in enumerate(points + [dict(phi=6)])]
    seed = {"status": "ok", "result": {"info": {"state": "buckled", "Lambda": 9.0}}}
    recs = solve_chain("warmtoy", chain, {}, seed)
    assert [r["warm_start"] for r in recs] == [True, True, True] and toy[2]["guess"] == 9.0
    assert [r["status"] for r in recs] == ["ok", "ok", "error"] and "toy fails" in recs[2]["error"]
