"""The numbers in the notebooks' prose come from their computation (issue 31, item 1; the rules are in
tests/notebook_prose.py): every notebook passes the check, a wrong number planted in a copy of one fails it, and the
rules of the check, one by one."""
import pathlib
import shutil
import subprocess
import sys

import nbformat
import pytest

from notebook_prose import Finding, check, numbers

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_number_in_a_notebooks_prose_is_computed_an_input_or_opted_out(path):
    findings = check(path)
    assert not findings, "\n".join(map(str, findings))


#: the planted number: notebook 12 states the ground state's energy, printed by its first cell as -0.22029583
PLANTED = ("12_state_space", "$|E_{\\rm ground}| = 0.220$", "$|E_{\\rm ground}| = 0.230$")


def _planted_copy(tmp_path):
    stem, right, wrong = PLANTED
    shutil.copy(ROOT / "notebooks" / "sanitize.cfg", tmp_path)
    nb = nbformat.read(ROOT / "notebooks" / f"{stem}.ipynb", as_version=4)
    (cell,) = [i for i, c in enumerate(nb.cells) if c.cell_type == "markdown" and right in c.source]
    nb.cells[cell].source = nb.cells[cell].source.replace(right, wrong)
    nbformat.write(nb, tmp_path / f"{stem}.ipynb")
    return tmp_path / f"{stem}.ipynb", cell


def test_a_wrong_number_planted_in_a_copy_of_a_notebook_is_found(tmp_path):
    path, cell = _planted_copy(tmp_path)
    assert [(f.notebook, f.cell, f.number) for f in check(path)] == [(path.name, cell, "0.230")]


@pytest.mark.slow
def test_the_command_line_names_the_notebook_the_cell_and_the_number_and_exits_1(tmp_path):
    path, cell = _planted_copy(tmp_path)
    script = str(ROOT / "tests" / "notebook_prose.py")
    bad = subprocess.run([sys.executable, script, str(path)], capture_output=True, text=True)
    assert bad.returncode == 1, bad.stderr
    assert bad.stdout.startswith(f"{path.name}:cell {cell}: number 0.230 in "), bad.stdout
    good = subprocess.run([sys.executable, script, str(ROOT / "notebooks" / f"{PLANTED[0]}.ipynb")],
                          capture_output=True, text=True)
    assert (good.returncode, good.stdout) == (0, ""), good.stdout + good.stderr


def _found(tmp_path, prose, output="", code="x = 2.5"):
    """The numbers check() reports in a notebook of one code cell (its source and printed output) and one markdown
    cell of prose."""
    cell = nbformat.v4.new_code_cell(code)
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=output)]
    nb = nbformat.v4.new_notebook(cells=[cell, nbformat.v4.new_markdown_cell(prose)])
    nbformat.write(nb, tmp_path / "t.ipynb")
    return [f.number if f.why == Finding.why else f.why for f in check(tmp_path / "t.ipynb")]


@pytest.mark.parametrize("prose, output, found", [
    ("the barrier is 0.119", "barrier 0.1192", []),                 # rounded to the prose's digits
    ("the barrier is 0.119", "barrier 0.1197", ["0.119"]),          # 0.1197 is 0.120
    ("the barrier is 0.1192", "barrier 0.119", ["0.1192"]),         # more digits than were printed
    ("the barrier is 0.125", "barrier 0.121", ["0.125"]),
    ("the barrier is ≈ 0.125", "barrier 0.121", []),                # ≈ loosens by a digit
    ("the barrier is $\\approx 0.125$", "barrier 0.121", []),
    ("the barrier is ~0.125", "barrier 0.121", []),
    ("the barrier is ~0.125", "barrier 0.115", ["0.125"]),          # ... by one digit
    ("the barrier is ≈ 0.12", "barrier 0.135", ["0.12"]),           # ... and 10 % at most
    ("off by 7.5 %", "ratio 0.075", []),                            # a percentage matches its ratio
    ("off by 7.5 %", "ratio 1.0753", []),
    ("off by 7.5 %", "7.53 %", []),
    ("off by 7.5 %", "ratio 0.08", ["7.5 %"]),
    ("off by $+7.5\\,\\%$", "ratio 0.08", ["7.5\\,\\%"]),
    ("an error of $2.6\\cdot10^{-5}$", "2.6e-05", []),               # scientific forms
    ("an error of 2·10⁻⁵", "2e-05", []),
    ("an error of $10^{-4}$", "1.2e-04", []),
    ("an error of 1e-4", "3e-04", ["1e-4"]),
    ("half the load is 1.25, the excess 0.5, the inverse 0.4", "", []),  # one step from the input 2.5
    ("$\\sqrt{12\\eta/\\varepsilon}$, $0.5<\\eta<100$, $u^4/4$", "", []),  # formula constants
    ("$\\Lambda = 34.6$", "", ["34.6"]),                               # ... but not a number with more digits
    ("Fig. 3, §7e, notebook 05b, cells 3 and 4 (Smith 2006)", "", []),  # references
    ("1. first\n2. second\n## 3. A section", "", []),
    ("[see](https://example.org/v1/37.5) and <!-- 0.337 -->", "", []),
    ("a cell 20 µm long", "", ["20"]),                              # a unit after "cell": not a reference
    ("a 3.6 min run <!-- prose-number: 3.6 — from benchmarks/RESULTS.md, not computed here -->", "", []),
    ("a 3.6 min run <!-- prose-number: 3.6 -->", "", ["is an opt-out that states no reason", "3.6"]),
    ("a 3.6 min run <!-- prose-number: 3.7 — a typo -->", "", ["is opted out but not stated in the cell", "3.6"]),
])
def test_the_rules(tmp_path, prose, output, found):
    assert _found(tmp_path, prose, output) == found


def test_arithmetic_on_two_literals_is_not_an_input(tmp_path):
    assert _found(tmp_path, "us - eps = 1.39, us * eps = 0.014", code="us, eps = 1.4, 0.01") == ["1.39", "0.014"]


def test_comments_are_prose_and_code_is_input(tmp_path):
    code = "tol = 0.37  # prose: 0.38\n# the paper's 4.5\n# prose-number: 4.5 — a literature value, not computed here"
    assert _found(tmp_path, "the tolerance 0.37", code=code) == ["0.38"]


def test_a_cell_marked_nbval_ignore_output_computes_nothing(tmp_path):
    assert _found(tmp_path, "the barrier is 0.119", "0.119", code="# NBVAL_IGNORE_OUTPUT\nx = 1") == ["0.119"]


def test_numbers_reads_values_and_precision():
    (n,) = numbers("is $1.7\\cdot10^{-5}$")
    assert (n.value, n.tol) == (pytest.approx(1.7e-5), pytest.approx(0.05e-5))
    assert [round(n.value, 12) for n in numbers("1e-4, 10^{-4}, 10⁻⁴, 3 × 10^4, 12.5")] == [1e-4, 1e-4, 1e-4, 3e4, 12.5]
