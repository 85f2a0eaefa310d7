"""Loading scenarios: the shipped named scenarios, a user's file, inline
text, layered file → named scenario → inline text on the defaults (as Drake's
hardware_sim and MIT manipulation's `LoadScenario`), with strict key and type
checks so that every mistake is one clear line; and the resolved scenario
written next to results and reloaded exactly (`dump_scenario` /
`scenario_from_yaml`).
"""

import copy
import dataclasses as dc
import typing
from importlib import resources
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from catchthrow.config.errors import ScenarioError
from catchthrow.config.schema import Scenario
from catchthrow.config.validation import validate

SCENARIOS_FILE = "scenarios.yaml"


def _shipped_scenarios_text() -> str:
    return resources.files("catchthrow.config").joinpath(SCENARIOS_FILE).read_text()


def shipped_scenario_names() -> list[str]:
    return list(yaml.safe_load(_shipped_scenarios_text()).keys())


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


def _apply(scenario: Scenario, text: str, where: str) -> Scenario:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0]
        raise ScenarioError(f"{where}: not valid YAML ({first})") from None
    if data is None:
        return scenario
    _check_tree(Scenario, data, "")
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
        if not path.is_file():
            raise ScenarioError(f"--scenario_file: {path} does not exist")
        file_text = path.read_text()
    else:
        file_text = _shipped_scenarios_text()
    try:
        named = yaml.safe_load(file_text) or {}
    except yaml.YAMLError as e:
        raise ScenarioError(f"--scenario_file: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(named, dict):
        raise ScenarioError("--scenario_file: expected a mapping of scenario names")
    scenario = Scenario()
    name = scenario_name or ("default" if scenario_file is None else None)
    if name is not None:
        if name not in named:
            raise ScenarioError(
                f"--scenario_name: {name!r} is not a scenario (choose from: {', '.join(named)})"
            )
        body = named[name] or {}
        body = dict(body)
        body.setdefault("name", name)
        scenario = _apply(scenario, yaml.safe_dump(body), f"scenario {name!r}")
    if scenario_text:
        scenario = _apply(scenario, scenario_text, "--scenario_text")
    validate(scenario, check_reach=validate_reach)
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    return yaml_dump_typed(scenario)


def scenario_from_yaml(text: str) -> Scenario:
    """Reload a resolved scenario as written next to results."""
    return _apply(Scenario(), text, "scenario")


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
