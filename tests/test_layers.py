"""The package's layers, read from its own imports: no module imports a higher layer.

The order (README, Architecture): physics < aerodynamics, files, seeds < config < designs < robot < planning <
perception < oracle < systems < sim < runner < reporting < cli. Pure layers (physics,
config's schema, planning, perception) hold no Drake systems.
"""

import ast
from pathlib import Path

import pytest

import catchthrow

PACKAGE_DIR = Path(catchthrow.__file__).parent
LAYERS = (
    "physics", "aerodynamics", "files", "seeds", "config", "designs", "robot", "planning", "perception", "oracle", "systems", "sim", "runner",
    "reporting", "cli",
)
# Pure math: may use numpy/scipy, not Drake's systems framework or plant.
PURE_LAYERS = ("physics", "aerodynamics", "files", "seeds", "planning", "perception")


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
            # `from catchthrow import x` names submodule x
            if node.module == "catchthrow":
                out += [f"catchthrow.{a.name}" for a in node.names]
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
