"""The README's API snippet runs as written (on a take made here, named as the README names it)."""

from __future__ import annotations

import re
from pathlib import Path

from click.testing import CliRunner

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_readme_api_snippet_runs_as_written(tmp_path, monkeypatch, capsys):
    from gaitrt.cli import main

    snippets = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert snippets, "the README has a Python snippet"
    monkeypatch.chdir(tmp_path)
    assert CliRunner().invoke(main, ["simulate", "stand 2s, walk 4s", "-o", "take.csv"]).exit_code == 0
    exec(compile(snippets[0], str(README), "exec"), {})  # the API snippet of "Use" (the later ones are fragments)
    printed = capsys.readouterr().out.splitlines()
    assert any("-> walk" in line for line in printed), printed
