"""The import graph of ``cosim``, lazy imports included: one way, top to bottom, no circle.

The layers are the ones ``cosim/__init__.py`` states; a module importing one above it fails here.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# (prefix, rank): the longest matching prefix decides; a higher rank sits higher
LAYERS = [
    ("cosim.__main__", 10),
    ("cosim.cli", 9),
    ("cosim.commands", 9),
    ("cosim.commands_identify", 9),
    ("cosim.commands_cache", 9),
    ("cosim.api", 8),
    ("cosim.studies", 7),
    ("cosim.bench", 7),
    ("cosim.export", 7),
    ("cosim.commissioning", 7),
    ("cosim.runner", 6),
    ("cosim.controllers", 6),
    ("cosim.precompute", 6),
    ("cosim.results", 5),
    ("cosim.fmu.isolation", 4),
    ("cosim.master", 3),
    ("cosim.fmu", 2),
    ("cosim.sensors", 2),
    ("cosim.scenario_files", 1),
    ("cosim.scenario", 1),
    ("cosim.scenario_identify", 1),
    ("cosim.scenario_trajectory", 1),
    ("cosim.validation", 1),
    ("cosim.versions", 1),
    ("cosim.budget", 1),
    ("cosim.cache", 1),
    ("cosim.progress", 1),
    ("cosim.errors", 1),
]


def _modules(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for p in (root / "cosim").rglob("*.py"):
        name = ".".join(p.relative_to(root).with_suffix("").parts)
        out[name.removesuffix(".__init__")] = p
    return out


def _edges(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Every module each module imports, wherever the import stands (functions included)."""
    out: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        package = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    base = ".".join(parts[: len(parts) - node.level + 1])
                    mod = base + ("." + node.module if node.module else "")
                else:
                    mod = node.module or ""
                targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in mods:
                    t = t.rsplit(".", 1)[0] if "." in t else ""
                if not t or t == m:
                    continue
                # a package's own __init__ and its children: re-exports, not layering
                if mods[t].name == "__init__.py" and m.startswith(t + "."):
                    continue
                if mods[m].name == "__init__.py" and t.startswith(m + "."):
                    continue
                out[m].add(t)
    return out


def _rank(m: str) -> int | None:
    best = None
    for prefix, rank in LAYERS:
        if (m == prefix or m.startswith(prefix + ".")) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, rank)
    return best[1] if best else None


def test_every_module_has_a_layer():
    unplaced = [m for m in _modules() if _rank(m) is None and m not in ("cosim", "cosim.studies", "cosim.bench")]
    assert not unplaced, f"place these in LAYERS and in cosim/__init__.py's docstring: {unplaced}"


def _upward(g: dict[str, set[str]]) -> list[str]:
    ups = []
    for m, targets in g.items():
        for t in targets:
            a, b = _rank(m), _rank(t)
            if a is not None and b is not None and b > a:
                ups.append(f"{m} (layer {a}) imports {t} (layer {b})")
    return ups


def test_imports_run_one_way():
    ups = _upward(_edges(_modules()))
    assert not ups, "\n".join(ups)


def _circle(g: dict[str, set[str]]) -> list[str] | None:
    seen: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        seen[v] = 1
        stack.append(v)
        for w in sorted(g[v]):
            if seen.get(w) == 1:
                return stack[stack.index(w) :] + [w]
            if w not in seen:
                found = visit(w)
                if found:
                    return found
        seen[v] = 2
        stack.pop()
        return None

    for v in sorted(g):
        if v not in seen:
            circle = visit(v)
            if circle:
                return circle
    return None


def test_no_import_circle():
    circle = _circle(_edges(_modules()))
    assert circle is None, " -> ".join(circle)


def test_the_cli_is_imported_by_no_other_module():
    importers = sorted(m for m, t in _edges(_modules()).items()
                       if "cosim.cli" in t and m not in ("cosim.cli", "cosim.__main__"))  # fmt: skip
    assert importers == [], importers


def test_the_checker_sees_an_upward_import(tmp_path):
    """The check itself can fail: a lazy import of the runner inside the master is caught, and its circle."""
    fake = tmp_path / "cosim"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "master.py").write_text("def f():\n    from .runner import prepare\n")
    (fake / "runner.py").write_text("from .master import f\n")
    g = _edges(_modules(tmp_path))
    assert _upward(g) == ["cosim.master (layer 3) imports cosim.runner (layer 6)"]
    assert _circle(g) is not None
