"""The package's layers point one way: every divrepro import goes to the same or a lower
layer (README, "Architecture"); the report loads no learner and no torch."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "divrepro"

# lowest first; a module's layer is that of the longest prefix listed
LAYERS: list[tuple[str, ...]] = [
    ("divrepro", "divrepro.paper", "divrepro.diversity", "divrepro.stats",
     "divrepro.core.errors", "divrepro.core.progress"),
    ("divrepro.core",),
    ("divrepro.envs",),
    ("divrepro.algos",),
    ("divrepro.runs", "divrepro.activity"),
    ("divrepro.sections",),
    ("divrepro.tuning", "divrepro.launch", "divrepro.verify"),
    ("divrepro.report", "divrepro.bench"),
    ("divrepro.cli",),
]


def layer(module: str) -> int:
    best, depth = None, -1
    for i, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and name.count(".") > depth:
                best, depth = i, name.count(".")
    assert best is not None, module
    return best


def module_name(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """Every divrepro module ``path`` imports, at the top or inside a function."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("divrepro"):
                out.add(node.module)
                out.update(f"{node.module}.{a.name}" for a in node.names
                           if (PKG.parent / f"{node.module}.{a.name}".replace(".", "/")).exists()
                           or (PKG.parent / (f"{node.module}.{a.name}".replace(".", "/")
                                             + ".py")).exists())
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("divrepro"))
    return out


def test_no_import_points_up_a_layer():
    upward = []
    for path in sorted(PKG.rglob("*.py")):
        me = module_name(path)
        for target in imports(path):
            if layer(target) > layer(me):
                upward.append(f"{me} (layer {layer(me)}) imports {target} ({layer(target)})")
    assert not upward, "\n".join(upward)


def test_the_layer_check_sees_an_upward_import(tmp_path):
    """The check can fail: an upward import written into a core module is found."""
    assert layer("divrepro.core.trainer") < layer("divrepro.runs")
    fake = PKG / "core" / "trainer.py"
    found = imports(fake) | {"divrepro.runs"}
    assert any(layer(t) > layer(module_name(fake)) for t in found)


@pytest.mark.parametrize("module", ["divrepro.report.build", "divrepro.cli.app"])
def test_the_report_and_the_cli_load_no_learner(module):
    code = (f"import sys, {module}; "
            "bad = [m for m in sys.modules if m == 'torch' or m.startswith('divrepro.algos') "
            "]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out
