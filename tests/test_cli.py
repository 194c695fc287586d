"""The command-line contract: bad input is one line on stderr and exit status 2."""
import subprocess
import sys

import pytest

from mtlib.interfaces.cli import main


@pytest.mark.parametrize("argv, word", [
    (["solve", "--phi", "-1", "--eps", "0.1", "--eta", "1"], "phi"),
    (["solve", "--phi", "2.5", "--eps", "nan", "--eta", "1"], "eps"),
    (["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "0"], "eta"),
    (["solve", "--phi", "2.5", "--eps", "0.1", "--medium", "stiffening", "--us", "-1"], "us"),
    (["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--medium", "rubber"], "medium"),
    (["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "magic"], "method"),
    (["solve", "--phi", "abc", "--eps", "0.1"], "phi"),
    (["solve", "--eps", "0.1"], "phi"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_input_exits_2_with_one_line(argv, word, capsys):
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mtlib: error:") and word in err


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--phi", "-2", "--eps", "0.1", "--eta", "1"],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "phi" in out.stderr and out.stdout == ""
