"""Loading scenarios: the shipped named scenarios, a user's file, inline
text, layered file → named scenario → inline text on the defaults (as Drake's
hardware_sim and MIT manipulation's `LoadScenario`), with strict key and type
checks so that every mistake is one clear line; and the resolved scenario
written next to results and reloaded exactly (`dump_scenario` /
`scenario_from_yaml`).
"""

import copy
import dataclasses as dc
import re
import typing
from importlib import resources
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from catchthrow.config.errors import ScenarioError
from catchthrow.config.schema import Scenario
from catchthrow.config.validation import validate

SCENARIOS_FILE = "scenarios.yaml"


class _StrictLoader(yaml.SafeLoader):
    """YAML as a user means it: a key given twice in one mapping is an error
    (PyYAML keeps the last silently), and `1e0` or `1.0e400` are numbers
    (YAML 1.1 reads a float without a dot, or with an exponent but no
    sign, as a string)."""


def _mapping_without_duplicates(loader: _StrictLoader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None,
                f"key {key!r} appears twice in one mapping (lines {seen[key] + 1} and {key_node.start_mark.line + 1})",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def strict_yaml(text: str, where: str):
    """Parse YAML strictly; one line naming `where` and the line on error."""
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f" line {mark.line + 1}:" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ScenarioError(f"{where}:{line} not valid YAML ({problem})") from None


def _read_text(path: Path) -> str:
    if path.is_dir():
        raise ScenarioError(f"--scenario_file: {path} is a directory, not a YAML file")
    if not path.is_file():
        raise ScenarioError(f"--scenario_file: {path} does not exist")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"--scenario_file: {path} is not UTF-8 text (byte {e.object[e.start]:#04x} at offset {e.start})") from None
    except OSError as e:
        raise ScenarioError(f"--scenario_file: {path} cannot be read ({e.strerror})") from None


def _shipped_scenarios_text() -> str:
    return resources.files("catchthrow.config").joinpath(SCENARIOS_FILE).read_text()


def shipped_scenario_names() -> list[str]:
    return list(strict_yaml(_shipped_scenarios_text(), "shipped scenarios").keys())


# ---------------------------------------------------------------------------
# Strict key/type checking, so that every mistake is one clear line.


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is list:
        return f"list of {_type_name(typing.get_args(tp)[0])}"
    return getattr(tp, "__name__", str(tp))


def _check_tree(schema, data, path: str) -> None:
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: expected a mapping, got {data!r}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dc.fields(schema)]
    for key, value in data.items():
        full = f"{path}.{key}" if path else str(key)
        if key not in names:
            raise ScenarioError(f"{full}: unknown key (allowed keys here: {', '.join(names)})")
        tp = hints[key]
        if dc.is_dataclass(tp):
            _check_tree(tp, value, full)
        elif typing.get_origin(tp) is list:
            (item,) = typing.get_args(tp)
            if not isinstance(value, list) or not all(_is_instance(v, item) for v in value):
                raise ScenarioError(f"{full}: {value!r} is not a {_type_name(tp)}")
        elif not _is_instance(value, tp):
            raise ScenarioError(f"{full}: {value!r} is not a {_type_name(tp)}")


def _is_instance(value, tp) -> bool:
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, tp)


def _apply(scenario: Scenario, data, where: str) -> Scenario:
    """`data` (parsed YAML) layered on `scenario`; errors name `where`."""
    if data is None:
        return scenario
    if not isinstance(data, dict):
        kind = type(data).__name__.replace("str", "string").replace("dict", "mapping")
        raise ScenarioError(f"{where}: expected a mapping of sections (ball, launcher, ...), got a {kind}")
    try:
        _check_tree(Scenario, data, "")
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    return yaml_load_typed(schema=Scenario, data=yaml.safe_dump(data), defaults=scenario)


def load_scenario(
    *,
    scenario_file: str | Path | None = None,
    scenario_name: str | None = None,
    scenario_text: str | None = None,
    validate_reach: bool = True,
) -> Scenario:
    """Layer file → named scenario → inline text on the defaults, then validate.

    Without a file, names refer to the shipped scenarios. Raises
    ScenarioError with one line naming the offending key.
    """
    if scenario_file is not None:
        path = Path(scenario_file)
        file_text, file_where = _read_text(path), str(path)
    else:
        file_text, file_where = _shipped_scenarios_text(), "shipped scenarios"
    named = strict_yaml(file_text, file_where) or {}
    if not isinstance(named, dict):
        raise ScenarioError(f"{file_where}: expected a mapping of scenario names to scenarios")
    scenario = Scenario()
    name = scenario_name
    if name is None:
        if scenario_file is None:
            name = "default"
        elif len(named) == 1:
            (name,) = named
        else:
            raise ScenarioError(
                f"--scenario_name: required with --scenario_file {file_where}, which holds {len(named)} scenarios "
                f"(choose from: {', '.join(map(str, named)) or 'none'})"
            )
    if name not in named:
        raise ScenarioError(f"--scenario_name: {name!r} is not a scenario (choose from: {', '.join(map(str, named))})")
    where = f"{file_where}: scenario {name!r}"
    body = {} if named[name] is None else named[name]
    if isinstance(body, dict):  # anything else: _apply says it is not a mapping
        body = {"name": name, **body}
    scenario = _apply(scenario, body, where)
    if scenario_text:
        scenario = _apply(scenario, strict_yaml(scenario_text, "--scenario_text"), "--scenario_text")
    try:
        validate(scenario, check_reach=validate_reach)
    except ScenarioError as e:
        if scenario_file is None:
            raise
        raise ScenarioError(f"{where}{' with --scenario_text' if scenario_text else ''}: {e}") from None
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    return yaml_dump_typed(scenario)


def scenario_from_yaml(text: str) -> Scenario:
    """Reload a resolved scenario as written next to results."""
    return _apply(Scenario(), strict_yaml(text, "scenario"), "scenario")


def with_overrides(scenario: Scenario, **section_fields) -> Scenario:
    """Copy with fields replaced, e.g. with_overrides(s, throw={"planner": "sequential"})."""
    out = copy.deepcopy(scenario)
    for section, fields in section_fields.items():
        if isinstance(fields, dict):
            target = getattr(out, section)
            for k, v in fields.items():
                setattr(target, k, v)
        else:
            setattr(out, section, fields)
    return out
