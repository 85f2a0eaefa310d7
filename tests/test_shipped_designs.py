"""The throw designs shipped with the package (`catchthrow.designs`): one
for every shipped scenario, for this code; read instead of computed; and
what this code computes (the slow tests compute the default design and a
small release library afresh)."""

from __future__ import annotations

import dataclasses as dc
import json

import numpy as np
import pytest

from catchthrow import designs as shipped
from catchthrow.config import load_scenario, scenario_from_yaml
from catchthrow.planning import design as design_mod
from catchthrow.planning.release import release_state
from catchthrow.robot.limits import THROW_SPEED_FRACTION

SHIPPED_TOLERANCE = 1e-6  # rad, rad/s, s: the same code on other BLAS kernels or core counts differs at ~1e-9


def _names(item) -> list[str]:
    design_name, library_name = design_mod.cache_file_names(item.scenario)
    return [design_name, library_name] if item.with_library else [design_name]


def test_every_shipped_scenario_has_its_design_for_this_code_and_nothing_stale_is_shipped():
    items = shipped.shipped_designs()
    assert {i.label for i in items} >= {"default", "pass_through", "pedestal_2p5", "paper_floor", "default quintic"}
    from catchthrow.planning import target_library

    wanted = {n for i in items for n in _names(i)} | {target_library.file_name(target_library.source_scenario())}
    present = {p.name for p in shipped.SHIPPED_DESIGNS_DIR.glob("*.json")}
    missing, stale = sorted(wanted - present), sorted(present - wanted)
    assert not missing and not stale, (
        f"shipped designs out of date for this code (missing {missing}, stale {stale}): "
        "run `python scripts/dev/ship_designs.py`"
    )
    for item in items:
        for name in _names(item):
            data = json.loads((shipped.SHIPPED_DESIGNS_DIR / name).read_text())
            # The file says which scenario it was computed for: this one, in every value the design reads.
            written_for = scenario_from_yaml(data["scenario"])
            assert design_mod.design_input_values(written_for) == design_mod.design_input_values(item.scenario)


def test_a_shipped_scenarios_design_is_read_from_the_package_and_nothing_is_computed(tmp_path, monkeypatch):
    monkeypatch.setenv("CATCHTHROW_CACHE", str(tmp_path / "cache"))

    def refuse(*_):
        raise AssertionError("computed a design the package ships")

    monkeypatch.setattr(design_mod, "compute_design", refuse)
    monkeypatch.setattr(design_mod, "compute_library", refuse)
    scenario = load_scenario(scenario_name="pass_through", scenario_text="throw: {planner: uct_online}")
    design = design_mod.load_design(scenario)
    assert design.fixed_release is not None and design.library is not None and len(design.library) > 0
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())
    # A scenario the package does not ship is computed (here: refused, so the call says so).
    with pytest.raises(AssertionError, match="computed a design"):
        design_mod.load_design(load_scenario(scenario_text="target: {distance_m: 2.4}"))


def _flat(design) -> np.ndarray:
    fr = design.fixed_release.to_dict()
    numbers = [design.q_ready_rad.ravel()]
    numbers += [np.concatenate([np.ravel(a), np.ravel(b)]) for a, b in design.catch_states]

    def walk(v):
        if isinstance(v, dict):
            for x in v.values():
                yield from walk(x)
        elif isinstance(v, list | tuple):
            for x in v:
                yield from walk(x)
        elif isinstance(v, int | float) and not isinstance(v, bool):
            yield float(v)

    numbers.append(np.array(list(walk(fr))))
    return np.concatenate(numbers)


@pytest.mark.slow
def test_the_shipped_default_design_is_what_this_code_computes(scenario, fresh_default_design, monkeypatch):
    ours = design_mod.load_design(scenario)  # the shipped file
    # Computed afresh by this code (conftest: one computation, shared with test_settings_reach) ...
    fresh, _ = fresh_default_design
    # ... which is what `use_cache=False` gives: it computes, it reads neither the shipped file nor the cache.
    monkeypatch.setattr(design_mod, "compute_design", lambda s: fresh if s == scenario else None)
    assert design_mod.load_design(scenario, use_cache=False) is fresh
    assert len(fresh.catch_states) == len(ours.catch_states)
    a, b = _flat(ours), _flat(fresh)
    assert a.shape == b.shape
    assert np.max(np.abs(a - b)) <= SHIPPED_TOLERANCE, f"largest difference {np.max(np.abs(a - b)):.3g}"


@pytest.mark.slow
def test_the_release_library_is_built_in_two_passes_and_every_entry_lands(scenario, design, monkeypatch):
    """`compute_library` as the shipped libraries were made, on fewer design
    launches and catch states (the shipped one takes minutes); the same for
    a `uct` and a `uct_online` scenario."""
    monkeypatch.setattr(design_mod, "LIBRARY_LAUNCHES", 4)
    small = dc.replace(design, catch_states=design.catch_states[:4])
    library = design_mod.compute_library(scenario, small)
    assert library is not None and len(library) >= 4
    for e in library.entries:
        r = release_state(e.q_r_rad, e.qd_r_radps, scenario.base_position_m(), scenario.landing_aim_m())
        assert r.landing_error_m < 1e-6
        assert e.load <= THROW_SPEED_FRACTION + 1e-6
    # The design's own catch states come first; the selector's catches over the launches (two passes) add more.
    own = [e for e in library.entries if any(np.array_equal(e.q_c_rad, q_c) for q_c, _ in small.catch_states)]
    assert own == library.entries[: len(own)]
    assert len(library) > len(own)
    # The planner is not in the cache key, so the library must not depend on it
    # (its second pass ranks catches by the library for every planner).
    online = dc.replace(scenario, throw=dc.replace(scenario.throw, planner="uct_online"))
    assert design_mod.compute_library(online, small).to_dict() == library.to_dict()


def test_every_shipped_target_library_entry_lands_on_its_target_and_throws_within_the_limits():
    """Checked with the throw oracle's own exact check (coverage/throw_oracle.py), not the builder's:
    each entry, from its own catch state at its own release time, lands on its grid target by eq. (11)
    and keeps the throw within THROW_SPEED_FRACTION of rated speed and the acceleration bound, to the
    builder's sampled check (it misses a peak by at most 0.3 %: 26 of 722 entries exceed 0.95,
    the largest at 0.9523; the trial's exact check at t_c decides)."""
    import numpy as np

    from catchthrow.coverage.throw_oracle import hermite_throw_load
    from catchthrow.planning import target_library
    from catchthrow.planning.release import release_state
    from catchthrow.robot.limits import THROW_SPEED_FRACTION

    scenario = target_library.source_scenario()
    library = target_library.load_target_library(scenario)
    assert library is not None
    cells = [c for c in library.cells if c.entries]
    assert {c.height_m for c in cells} == set(target_library.TARGET_HEIGHTS_M)
    assert min(c.distance_m for c in cells) == target_library.TARGET_DISTANCES_M[0]
    base = scenario.base_position_m()
    for cell in cells:
        aim = library.cell_aim_m(cell)
        for e in cell.entries:
            assert release_state(e.q_r_rad, e.qd_r_radps, base, aim).landing_error_m < 1e-6
            load = hermite_throw_load("cubic", np.array(e.q_c_rad), np.array(e.qd_c_radps), np.array(e.q_r_rad),
                                      np.array(e.qd_r_radps), e.release_offset_s, library.tail_s)
            assert load is not None and load <= THROW_SPEED_FRACTION * 1.005, (cell.distance_m, load)
