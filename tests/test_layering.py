"""The layers of docs/ARCHITECTURE.md: a lower layer never imports a higher one."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "proxops"

# lowest first; a module may import its own layer and any layer to its left
LAYERS = ["validation", "numerics", "astro", "ibs", "sets", "control", "estimation", "sim",
          "campaign", "report", "scenarios", "bench", "cli", "__main__"]
RANK = {name: i for i, name in enumerate(LAYERS)}
# estimation sits beside control (neither imports the other)
PEERS = {("control", "estimation"), ("estimation", "control")}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "proxops" or len(parts) < 2:
        return None
    return parts[1]


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module


def _files():
    return sorted(p for p in SRC.rglob("*.py"))


def test_every_layer_is_known():
    unknown = {p.relative_to(SRC).parts[0].removesuffix(".py") for p in _files()}
    unknown -= set(LAYERS) | {"__init__"}
    assert not unknown, f"add {unknown} to LAYERS (and to docs/ARCHITECTURE.md)"


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_upward_import(path):
    own = path.relative_to(SRC).parts[0].removesuffix(".py")
    if own == "__init__":
        return
    bad = []
    for line, module in _imports(path):
        other = _layer(module)
        if other is None or other == own or other not in RANK:
            continue
        if RANK[other] > RANK[own] or (own, other) in PEERS:
            bad.append(f"line {line}: {module}")
    assert not bad, f"{own} imports a higher layer: {bad}"
