"""`import mtlib` and the commands that need no solver stay light: nothing heavy (SymPy, SciPy, matplotlib,
Dask) is imported before it is needed (issue 15; the numbers are in benchmarks/RESULTS.md, "Build, test and start-up times")."""
import json
import subprocess
import sys

HEAVY = ("sympy", "scipy", "matplotlib", "dask")


def _heavy_after(code: str) -> list[str]:
    probe = f"import json, sys\n{code}\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_mtlib_imports_nothing_heavy_until_a_name_is_used():
    assert _heavy_after("import mtlib; mtlib.__version__") == []
    assert "sympy" in _heavy_after("import mtlib; mtlib.Params")  # the model layer is SymPy's


def test_the_help_of_the_command_line_needs_no_solver():
    code = ("from mtlib.interfaces.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit as e:\n    assert e.code == 0")
    assert _heavy_after(code) == []


def test_solve_still_lists_the_methods_in_its_help(capsys):
    from mtlib.interfaces.cli import main

    try:
        main(["solve", "--help"])
    except SystemExit as exc:
        assert exc.code == 0
    out = capsys.readouterr().out
    assert "--method" in out and "asymptotic" in out and "variational" in out


def test_every_public_name_is_there_on_first_use():
    import mtlib

    assert set(mtlib.__all__) == set(mtlib._LAZY), "a name of __all__ needs its entry in mtlib._LAZY (and back)"
    missing = [n for n in mtlib.__all__ if getattr(mtlib, n, None) is None]
    assert not missing, missing
