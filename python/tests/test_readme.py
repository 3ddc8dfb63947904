"""The Python examples of python/README.md run as written (from the repository root)."""

import os
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "python" / "README.md").read_text(), re.S)


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_readme_block_runs(i, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    if "to_pandas" in BLOCKS[i]:
        pytest.importorskip("pandas")
    exec(compile(BLOCKS[i], f"python/README.md block {i}", "exec"), {})
    out = capsys.readouterr().out
    if "except dcarc.ScenarioError" in BLOCKS[i]:
        # The error example printed the key path, value and rule.
        assert "controller.k" in out and "-1" in out


def test_readme_has_the_blocks():
    assert len(BLOCKS) >= 2 and any("controller()" in b for b in BLOCKS)
