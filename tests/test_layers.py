"""The package's layers, read from its own imports: no module imports a
higher layer, and no modules import each other in a circle.

The order (README, Layout): flight, files, seeds < config < designs < robot <
planning < records < perception < systems < sim < runner < reporting <
hardware < coverage < learning < cli (< __main__, `python -m catchthrow`). Pure layers (flight, files, seeds, planning, records,
perception) hold no Drake.
"""

import ast
from pathlib import Path

import pytest

import catchthrow

PACKAGE_DIR = Path(catchthrow.__file__).parent
LAYERS = (
    "flight", "files", "seeds", "config", "designs", "robot", "planning", "records", "perception", "systems", "sim",
    "runner", "reporting", "hardware", "coverage", "learning", "cli", "__main__",
)
# Pure math: may use numpy/scipy, not Drake's systems framework or plant.
PURE_LAYERS = ("flight", "files", "seeds", "planning", "records", "perception")


def _layer(module: str) -> str:
    parts = module.split(".")
    assert parts[0] == "catchthrow", module
    return parts[1] if len(parts) > 1 else "catchthrow"


def _modules():
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        rel = path.relative_to(PACKAGE_DIR.parent).with_suffix("")
        name = ".".join(rel.parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        yield name, path


def _imports(path: Path) -> list[str]:
    """Every module imported anywhere in the file (function-level imports too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
            # `from catchthrow.runner import worker` may name submodule worker
            out += [f"{node.module}.{a.name}" for a in node.names]
    return out


MODULES = list(_modules())


def test_every_module_sits_in_a_layer():
    for name, _ in MODULES:
        layer = _layer(name)
        assert layer == "catchthrow" or layer in LAYERS, f"{name}: not in a layer of {LAYERS}"


@pytest.mark.parametrize("name, path", MODULES, ids=[m for m, _ in MODULES])
def test_no_module_imports_a_higher_layer(name, path):
    layer = _layer(name)
    if layer == "catchthrow":
        return
    rank = LAYERS.index(layer)
    for imported in _imports(path):
        if imported.split(".")[0] != "catchthrow" or imported == "catchthrow":
            continue
        other = _layer(imported)
        assert LAYERS.index(other) <= rank, f"{name} ({layer}) imports {imported} ({other}), a higher layer"


@pytest.mark.parametrize(
    "name, path", [(m, p) for m, p in MODULES if _layer(m) in PURE_LAYERS], ids=lambda x: str(x)
)
def test_pure_layers_hold_no_drake(name, path):
    drake = [m for m in _imports(path) if m.split(".")[0] == "pydrake"]
    assert not drake, f"{name} is pure math but imports {drake}"


def test_the_check_sees_an_upward_import(tmp_path):
    """The parser finds function-level imports (where an upward import would hide)."""
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from catchthrow.reporting.plots import trial_figures\n")
    assert "catchthrow.reporting.plots" in _imports(f)


def _import_graph(modules: list[tuple[str, Path]]) -> dict[str, set[str]]:
    """Module → the package's modules it imports (anywhere in the file): an
    import of `a.b.c` names module a.b.c if there is one, else package a.b."""
    names = {name for name, _ in modules}
    graph: dict[str, set[str]] = {}
    for name, path in modules:
        targets = set()
        for imported in _imports(path):
            while imported and imported not in names:
                imported = imported.rpartition(".")[0]
            if imported and imported != name:
                targets.add(imported)
        graph[name] = targets
    return graph


def find_circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle (a → b → … → a) of the graph, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_no_modules_import_each_other_in_a_circle():
    circle = find_circle(_import_graph(MODULES))
    assert circle is None, "import circle: " + " -> ".join(circle)


def test_the_circle_check_finds_a_circle_through_a_function_level_import(tmp_path):
    """A circle like experiment -> ray_backend -> experiment, one side imported inside a function."""
    pkg = tmp_path / "catchthrow" / "runner"
    pkg.mkdir(parents=True)
    (pkg / "experiment.py").write_text("from catchthrow.runner import ray_backend\n")
    (pkg / "ray_backend.py").write_text("def task():\n    from catchthrow.runner.experiment import run\n")
    (pkg / "pool.py").write_text("import numpy\n")
    modules = [(f"catchthrow.runner.{p.stem}", p) for p in sorted(pkg.glob("*.py"))]
    circle = find_circle(_import_graph(modules))
    assert circle is not None and set(circle) == {"catchthrow.runner.experiment", "catchthrow.runner.ray_backend"}
    (pkg / "ray_backend.py").write_text("import catchthrow.runner.pool\n")
    assert find_circle(_import_graph(modules)) is None


def test_no_module_is_over_500_lines():
    long = {name: n for name, path in MODULES if (n := len(path.read_text().splitlines())) > 500}
    assert not long, f"modules over 500 lines (split them by job): {long}"


def test_every_random_consumer_draws_its_own_stream():
    """Issue 14: the launcher and the grasp selector were both seeded
    [300, trial seed, 0] and drew the same numbers; now each consumer has its
    own child of the (scenario seed, trial seed) SeedSequence."""
    import numpy as np

    from catchthrow import seeds

    first = {c: seeds.rng(c, 300, 300).random(4) for c in seeds.CONSUMERS}
    for a in seeds.CONSUMERS:
        for b in seeds.CONSUMERS:
            if a != b:
                assert not np.allclose(first[a], first[b]), (a, b)
    np.testing.assert_array_equal(seeds.rng("launcher", 300, 300).random(4), first["launcher"])  # reproducible
    assert not np.allclose(seeds.rng("camera_noise", 300, 300, 1).random(4), seeds.rng("camera_noise", 300, 300, 2).random(4))
    assert not np.allclose(seeds.rng("launcher", 300, 301).random(4), first["launcher"])


def test_no_module_seeds_a_generator_of_its_own():
    """Every generator comes from catchthrow.seeds."""
    import re

    for name, path in MODULES:
        if name == "catchthrow.seeds":
            continue
        text = Path(path).read_text()
        assert not re.search(r"default_rng\(|SeedSequence\(|RandomState\(|np\.random\.seed\(", text), name
