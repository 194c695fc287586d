"""The README's Python example runs as a newcomer would run it (a fresh interpreter, the Agg backend, in an empty
folder) and prints what the README says it prints."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


@pytest.mark.slow
def test_the_python_example_prints_what_the_readme_says(tmp_path):
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    shown = re.search(r"```\n\nprints\n\n((?:    .*\n)+)", README).group(1)
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.splitlines() == [line[4:] for line in shown.splitlines()]
    assert (tmp_path / "profile.png").stat().st_size > 10_000  # the figure it says it draws
