"""The README's Python examples run as written (in a scratch folder, on the Agg backend)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import matplotlib
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_readme_opens_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    first_blocks = re.findall(r"```bash\n(.*?)```", text, flags=re.S)[:2]
    assert first_blocks[0].strip() == "pip install . && covplan demo"
    assert first_blocks[1].strip() == "python -m pytest -n 2"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert ci[-1] == "python -m pytest -n 2"  # CI runs exactly the README's command


def test_readme_has_the_python_blocks_the_runs_below_cover():
    """The block count the runs below are parametrised on: not zero, and every fence."""
    text = README.read_text(encoding="utf-8")
    assert len(python_blocks()) == text.count("```python\n") >= 1


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    matplotlib.use("Agg")
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    monkeypatch.chdir(tmp_path)
    code = python_blocks()[index]
    namespace: dict = {"__name__": "__readme__"}
    exec(compile(code, f"README.md python block {index}", "exec"), namespace)
    import matplotlib.pyplot as plt

    plt.close("all")
