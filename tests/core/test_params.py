"""Parameter records: paper defaults, YAML loading, validation messages, describe, round trip."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from kite_gu.core import params as prm
from kite_gu.core.errors import ConfigError


def test_defaults_are_the_papers_tables() -> None:
    s = prm.SystemParams()
    # tab:system_params
    assert s.wing.area == 9.0
    assert s.wing.span == 2.7
    assert s.wing.mass == 2.45
    assert s.tether.diameter == 0.003
    assert s.tether.density == 970.0
    assert s.environment.air_density == 1.2
    # tab:control_params_Ctrl
    assert s.actuator.omega_cl == 78.0
    assert s.actuator.zeta_cl == 0.7
    assert s.actuator.k_delta == 1.0
    # (the gains K_c this model needs differ from the table; docs/control.md says why)
    assert s.control.retraction.k_theta == -2.5
    assert s.control.retraction.k_sf == (-1.4, -4.6)
    assert s.control.retraction.k_sf_convention == "printed"
    assert s.control.theta_ref == 1.0
    # Three lines (sec:SystemDescription), 10 kW main generator.
    assert s.tether.n_lines == 3
    assert s.main_drum.power_max == 10_000.0


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return path


def test_load_params_overrides_and_keeps_defaults(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "wing:\n  area: 12.5\nwind:\n  speed: 7.0\n"
        "  gusts:\n    - {t_start: 3.0, speed_gain: 0.2}\n"
        "control:\n  retraction:\n    k_sf: [1.4, 4.6]\n    k_sf_convention: proposition1\n"
        "sim:\n  initial:\n    r: 120.0\n",
    )
    s = prm.load_params(path)
    d = prm.SystemParams()
    assert s.wing.area == 12.5
    assert s.wind.speed == 7.0
    assert s.control.retraction.k_sf == (1.4, 4.6)
    assert s.sim.initial.r == 120.0
    assert s.wind.gusts == (prm.Gust(t_start=3.0, speed_gain=0.2),)
    assert s.wind.gusts[0].duration == prm.Gust().duration
    # Everything else keeps its default.
    assert s.wing.span == d.wing.span
    assert s.wing.mass == d.wing.mass
    assert s.wind.direction == d.wind.direction
    assert s.sim.initial.theta == d.sim.initial.theta
    assert s.tether == d.tether
    assert s.actuator == d.actuator
    # Equal to building the same change by hand.
    expected = prm.replace_path(d, "wing.area", 12.5)
    expected = prm.replace_path(expected, "wind.speed", 7.0)
    expected = prm.replace_path(expected, "wind.gusts", (prm.Gust(t_start=3.0, speed_gain=0.2),))
    retraction = dataclasses.replace(
        d.control.retraction, k_sf=(1.4, 4.6), k_sf_convention="proposition1"
    )  # both at once: each alone has the wrong sign for the other
    expected = prm.replace_path(expected, "control.retraction", retraction)
    expected = prm.replace_path(expected, "sim.initial.r", 120.0)
    assert s == expected


def test_empty_yaml_gives_defaults(tmp_path: Path) -> None:
    assert prm.load_params(_write(tmp_path, "")) == prm.SystemParams()
    assert prm.load_params(None) == prm.SystemParams()


@pytest.mark.parametrize(
    "text, field, bad",
    [
        ("wing:\n  area: abc\n", "wing.area", "'abc'"),  # wrong type
        ("wing:\n  area: -2.0\n", "wing.area", "-2.0"),  # out of range
        ("sim:\n  initial:\n    theta: 2.0\n", "sim.initial.theta", "2.0"),  # nested range
        ("wingg:\n  area: 3.0\n", "wingg", "wingg"),  # unknown top-level key
        ("wing:\n  spam: 1.0\n", "wing.spam", "spam"),  # unknown nested key
        ("sim:\n  initial:\n    spam: 1\n", "sim.initial.spam", "spam"),
        ("wing: [1, 2]\n", "wing", "list"),  # not a mapping
        ("wing:\n  area: true\n", "wing.area", "True"),  # bool for a number
        ("tether:\n  n_lines: 2.5\n", "tether.n_lines", "2.5"),  # float for an int
        ("wind:\n  gusts:\n    - {speed_gain: 9.0}\n", "wind.gusts[0].speed_gain", "9.0"),
        ("control:\n  retraction:\n    k_sf: [1.0, x]\n", "control.retraction.k_sf[1]", "'x'"),
        ("wind:\n  speed: .nan\n", "wind.speed", "nan"),
    ],
)
def test_bad_yaml_values_are_refused_with_field_and_value(
    tmp_path: Path, text: str, field: str, bad: str
) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        prm.load_params(path)
    msg = str(info.value)
    assert field in msg
    assert bad in msg
    assert str(path) in msg  # the file is named too


def test_invalid_yaml_syntax_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, "wing: {area: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML") as info:
        prm.load_params(path)
    assert str(path) in str(info.value)


def test_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        prm.load_params(tmp_path / "nope.yaml")


def test_mapping_errors_name_the_field() -> None:
    with pytest.raises(ConfigError, match=r"^wing\.mass: .*-1\.0"):
        prm.load_params({"wing": {"mass": -1.0}})
    with pytest.raises(ConfigError, match=r"^parameters: expected a mapping"):
        prm.from_mapping(prm.SystemParams, [1, 2])  # type: ignore[arg-type]


def test_cross_field_rule_delta_max_times_k_delta_below_span() -> None:
    # 1.5 m * 2 = 3 m >= 2.7 m span.
    with pytest.raises(ConfigError, match=r"actuator\.delta_max") as info:
        prm.load_params({"actuator": {"delta_max": 1.5, "k_delta": 2.0}})
    assert "3.0" in str(info.value)
    # Equal to the span is refused too (psi = asin(delta/d_s) would reach 90 deg).
    with pytest.raises(ConfigError, match=r"actuator\.delta_max"):
        prm.load_params({"actuator": {"delta_max": 2.7}})
    # Just below is fine; a wider wing allows a larger delta_max.
    assert prm.load_params({"actuator": {"delta_max": 2.69}}).actuator.delta_max == 2.69
    s = prm.load_params({"actuator": {"delta_max": 2.9}, "wing": {"span": 3.0}})
    assert s.actuator.delta_max == 2.9


def test_cross_field_rule_initial_length_above_minimum() -> None:
    with pytest.raises(ConfigError, match=r"sim\.initial\.r"):
        prm.load_params({"sim": {"initial": {"r": 1.5}, "min_tether_length": 2.0}})


def test_direct_construction_validates() -> None:
    with pytest.raises(ConfigError, match=r"area.*-1"):
        prm.WingParams(area=-1)
    with pytest.raises(ConfigError, match="zeta_cl"):
        prm.ActuatorParams(zeta_cl=0.0)  # open lower bound
    with pytest.raises(ConfigError, match="k_theta"):
        prm.RetractionParams(k_theta=0.0)  # must be < 0
    with pytest.raises(ConfigError, match="k_sf"):
        prm.RetractionParams(k_sf=(1.0, 2.0, 3.0))
    with pytest.raises(ConfigError, match="aero_alpha"):
        prm.WingParams(aero_alpha=(0.0, 0.1, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6))  # not increasing
    with pytest.raises(ConfigError, match="aero_cl"):
        prm.WingParams(aero_cl=(0.1, 0.2))  # length mismatch
    with pytest.raises(ConfigError, match="wing"):
        prm.SystemParams(wing=prm.TetherParams())  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"actuator\.delta_max"):
        prm.SystemParams(actuator=prm.ActuatorParams(delta_max=2.8))
    # Boundaries: closed bounds accept the bound itself.
    assert prm.TetherParams(inertia_mass_fraction=0.0).inertia_mass_fraction == 0.0
    assert prm.TetherParams(inertia_mass_fraction=1.0).inertia_mass_fraction == 1.0
    with pytest.raises(ConfigError):
        prm.TetherParams(inertia_mass_fraction=1.0 + 1e-12)


def _leaf_names(cls: type, prefix: str = "") -> list[str]:
    """Dotted names of every leaf field, found independently of describe()."""
    names: list[str] = []
    for f in dataclasses.fields(cls):
        if "record" in f.metadata:
            names += _leaf_names(f.metadata["record"], f"{prefix}{f.name}.")
        elif "items" in f.metadata:
            names += _leaf_names(f.metadata["items"], f"{prefix}{f.name}[i].")
        else:
            names.append(f"{prefix}{f.name}")
    return names


def test_describe_lists_every_leaf_with_a_unit() -> None:
    rows = prm.describe()
    by_name = {row[0]: row for row in rows}
    assert len(by_name) == len(rows), "duplicate rows"
    leaves = _leaf_names(prm.SystemParams)
    assert len(leaves) > 60
    for name in leaves:
        assert name in by_name, name
        row = by_name[name]
        assert len(row) == 6
        assert isinstance(row[2], str) and row[2].strip(), f"{name}: no unit"
        assert row[4].strip(), f"{name}: no description"
    # The only non-leaf rows are the two event lists.
    assert set(by_name) - set(leaves) == {"wind.gusts", "wind.direction_changes", "sim.faults"}
    # Spot checks of content.
    assert by_name["wing.area"][1:3] == ("9", "m^2")
    assert by_name["wing.area"][5] == prm.PAPER_SYS
    assert by_name["actuator.omega_cl"][2] == "rad/s"
    assert by_name["main_drum.power_max"][2] == "W"


def test_to_mapping_from_mapping_round_trip() -> None:
    d = prm.SystemParams()
    assert prm.from_mapping(prm.SystemParams, prm.to_mapping(d)) == d
    s = prm.load_params(
        {
            "wing": {"area": 10.0},
            "wind": {
                "gusts": [{"t_start": 1.0}, {"t_start": 9.0, "speed_gain": -0.3}],
                "direction_changes": [{"t_start": 2.0, "change": 0.4}],
            },
            "sim": {"seed": 12, "initial": {"theta": 0.9}},
        }
    )
    m = prm.to_mapping(s)
    assert isinstance(m["wing"]["aero_alpha"], list)  # plain YAML/JSON types
    assert m["wind"]["gusts"][1] == prm.to_mapping(prm.Gust(t_start=9.0, speed_gain=-0.3))
    back = prm.from_mapping(prm.SystemParams, m)
    assert back == s
    assert back != d
    # Through YAML text as well.
    import yaml

    assert prm.load_params(yaml.safe_load(yaml.safe_dump(m))) == s


def test_replace_path_sets_one_field_and_validates() -> None:
    d = prm.SystemParams()
    s = prm.replace_path(d, "wind.speed", 9.5)
    assert s.wind.speed == 9.5
    assert dataclasses.replace(s, wind=d.wind) == d  # nothing else changed
    assert d.wind.speed == 5.0  # the original is untouched (frozen records)
    s = prm.replace_path(d, "sim.initial.theta", 0.9)
    assert s.sim.initial.theta == 0.9 and s.sim.initial.r == d.sim.initial.r
    assert prm.replace_path(d, "wing.aero_cl", [0.1] * 8).wing.aero_cl == (0.1,) * 8
    with pytest.raises(ConfigError, match=r"area.*-1\.0"):
        prm.replace_path(d, "wing.area", -1.0)
    with pytest.raises(ConfigError, match="unknown parameter"):
        prm.replace_path(d, "wing.nope", 1.0)
    with pytest.raises(ConfigError, match="unknown parameter"):
        prm.replace_path(d, "nope", 1.0)
    # The cross-field rule of SystemParams is checked too.
    with pytest.raises(ConfigError, match=r"actuator\.delta_max"):
        prm.replace_path(d, "actuator.delta_max", 2.8)
    with pytest.raises(ConfigError, match="bool"):
        prm.replace_path(d, "wing.mass", True)


def test_replace_path_errors_name_the_dotted_field() -> None:
    with pytest.raises(ConfigError, match=r"wing\.area"):
        prm.replace_path(prm.SystemParams(), "wing.area", -1.0)


def test_records_are_frozen() -> None:
    s = prm.SystemParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.wing.area = 3.0  # type: ignore[misc]
    assert math.isclose(s.wing.base_pitch, math.radians(-0.5))


def test_yaml_number_written_as_text_gets_a_hint(tmp_path) -> None:
    f = tmp_path / "p.yaml"
    f.write_text("wing:\n  area: 1e1\n")  # PyYAML reads 1e1 (no dot) as a string
    with pytest.raises(ConfigError, match=r"wing\.area.*1\.0e3"):
        prm.load_params(f)


def test_choice_fields_are_validated_and_described() -> None:
    from kite_gu.core.estimator import EstimatorParams

    assert EstimatorParams(direction_source="traction").direction_source == "traction"
    with pytest.raises(ConfigError, match=r"direction_source.*'wind'.*auto, anemometer, traction"):
        EstimatorParams(direction_source="wind")
    rows = {row[0]: row for row in prm.describe(EstimatorParams)}
    assert rows["direction_source"][1] == "auto"


def test_a_removed_parameter_loads_with_a_warning_naming_why():
    """control.supervisor.max_line_force was read by nothing (issue 12): the params.yaml of an
    older bag still loads, the value ignored, with a warning that says why; a misspelt
    parameter is still an error."""
    import warnings

    from kite_gu.core.params.schema import RemovedParameter

    data = {"control": {"supervisor": {"max_line_force": 2500.0, "cycles": 2}}}
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        p = prm.load_params(data)
    assert p.control.supervisor.cycles == 2
    assert not hasattr(p.control.supervisor, "max_line_force")
    assert [w.category for w in seen] == [RemovedParameter]
    assert "torque_max" in str(seen[0].message)
    with pytest.raises(ConfigError, match="max_line_forse: unknown parameter"):
        prm.load_params({"control": {"supervisor": {"max_line_forse": 2500.0}}})
