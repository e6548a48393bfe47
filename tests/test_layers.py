"""The house's layering: the runtime never imports training code, and the training commands
join the CLI through an entry point, loaded only when they run."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "gaitrt"


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_no_runtime_module_imports_training_code():
    offenders = {str(p.relative_to(PACKAGE)): sorted(n for n in _imports(p) if n.split(".")[0] in ("gaitrt_train", "torch")) for p in PACKAGE.rglob("*.py")}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_starting_the_cli_loads_no_training_code():
    code = "import sys; from gaitrt.cli import main; main.list_commands(None); print(sorted(m for m in sys.modules if m.startswith(('gaitrt_train', 'torch'))))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_command_list_names_train_and_evaluate_without_loading_them():
    from gaitrt.cli import main

    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0 and "train " in result.output and "evaluate " in result.output


def test_without_the_training_extra_train_has_help_and_says_what_to_install():
    from gaitrt.cli.group import _needs_training_extra

    stub = _needs_training_extra("train")
    helped = CliRunner().invoke(stub, ["--help"])
    assert helped.exit_code == 0 and "Train and score" in helped.output and "pip install ./export" in helped.output
    ran = CliRunner().invoke(stub, ["--config", "x.toml"])
    assert ran.exit_code == 2 and "needs the training extra" in ran.output


def test_with_the_training_extra_train_is_the_real_command():
    import pytest

    pytest.importorskip("gaitrt_train")
    from gaitrt.cli import main

    result = CliRunner().invoke(main, ["train", "--help"])
    assert result.exit_code == 0 and "--config" in result.output and "--resume" in result.output
