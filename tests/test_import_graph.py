"""The house's one-way rule, checked on the source: data -> models -> evaluation -> train, no import circles.

Every import counts, a function-level (lazy) one too: a lazy import hides a circle from Python, not from a reader.
Only `if TYPE_CHECKING:` blocks are left out (they never run). `from pkg import name` is an import of the module
`pkg.name` when there is one (a package's `__init__` importing its own modules is not a circle).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Lower layers never import higher ones (scripts/ and tests/ sit on top and may import anything).
LAYERS = ("data", "models", "evaluation", "train")


def _modules(root: Path) -> dict[str, Path]:
    out = {}
    for package in LAYERS:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules `name` imports (the nearest existing module of each dotted name)."""
    tree = ast.parse(path.read_text())
    skip = _type_checking_lines(tree)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: list[str] = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            targets += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # `from pkg import sub` imports the module pkg.sub; `from pkg import name` what defines the name.
            targets += [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
    found = set()
    for target in targets:
        while target and target not in modules:
            target = target.rpartition(".")[0]
        if target and target != name:
            found.add(target)
    return found


def _graph(root: Path = ROOT) -> dict[str, set[str]]:
    modules = _modules(root)
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(module: str) -> int:
    return LAYERS.index(module.split(".")[0])


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_nothing_imports_upward():
    upward = sorted(f"{a} -> {b}" for a, targets in _graph().items() for b in targets if _layer(b) > _layer(a))
    assert not upward, "imports against data -> models -> evaluation -> train:\n" + "\n".join(upward)


def test_no_import_circles():
    cycles = _cycles(_graph())
    assert not cycles, "import circles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def _room(module: str) -> str:
    """A module's room: its package's sub-package (data.collect.writer -> data.collect), or itself at the top
    (data.keys)."""
    return ".".join(module.split(".")[:2])


def _room_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    rooms: dict[str, set[str]] = {}
    for a, targets in graph.items():
        rooms.setdefault(_room(a), set()).update(_room(b) for b in targets if _room(b) != _room(a))
    return rooms


def test_the_rooms_of_a_package_import_one_way():
    """data/collect, data/segment, data/triplets, data/training, ...: a room may use another's modules, but two rooms
    never import each other (through any of their modules), so each can be read with the ones below it only."""
    cycles = _cycles(_room_graph(_graph()))
    assert not cycles, "rooms importing each other:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_room_check_itself_finds_two_rooms_importing_each_other(tmp_path):
    source = {
        "data/r/__init__.py": "",
        "data/r/a.py": "from data.s.b import f",
        "data/s/__init__.py": "",
        "data/s/b.py": "",
        "data/s/c.py": "from data.r.a import g",
    }
    for rel, text in source.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    graph = _graph(tmp_path)
    assert not _cycles(graph)  # no module circle ...
    assert _cycles(_room_graph(graph)) == [["data.r", "data.s"]]  # ... but the rooms read both ways


@pytest.mark.parametrize(
    ("source", "expected_cycle", "expected_upward"),
    [
        ({"data/a.py": "from data import b", "data/b.py": "def f():\n    from data.a import x"}, True, False),
        ({"data/a.py": "def f():\n    from train.loop import fit", "train/loop.py": ""}, False, True),
        # A TYPE_CHECKING import never runs; a package's __init__ importing its modules is not a circle.
        ({"data/a.py": "if TYPE_CHECKING:\n    from data.b import B", "data/b.py": "import data.a"}, False, False),
        (
            {"data/p/__init__.py": "from data.p.s import f", "data/p/s.py": "from data.p import t", "data/p/t.py": ""},
            False,
            False,
        ),
        # ... but importing a name the package's __init__ defines is.
        ({"data/p/__init__.py": "from data.p.s import f\nX = 1", "data/p/s.py": "from data.p import X"}, True, False),
    ],
)
def test_the_check_itself_finds_circles_and_upward_imports(tmp_path, source, expected_cycle, expected_upward):
    for rel, text in source.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    graph = _graph(tmp_path)
    assert bool(_cycles(graph)) == expected_cycle
    assert any(_layer(b) > _layer(a) for a, ts in graph.items() for b in ts) == expected_upward
