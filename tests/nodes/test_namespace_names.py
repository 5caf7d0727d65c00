"""The names of a ground unit in a namespace (kite_gu.ros.interface) and how a bag's unit is
found and read under the contract's names (kite_gu.analysis.rawbag.UnitNames)."""

from __future__ import annotations

from pathlib import Path

import pytest

from kite_gu import bag as kbag
from kite_gu.analysis.rawbag import UnitNames
from kite_gu.ros import interface as itf


def test_the_unit_topics_are_relative_the_global_ones_absolute():
    assert itf.relative(itf.LINE_ANGLES) == "gu/line_angles"
    assert itf.relative(itf.SIM_STATE) == "sim/state"
    for t in ("/clock", "/diagnostics", "/rosout", "/parameter_events"):
        assert itf.relative(t) == t
    # every topic of the contract is one or the other
    assert set(itf.GROUND_UNIT_TOPICS).isdisjoint(itf.GLOBAL_TOPICS)


@pytest.mark.parametrize(
    ("given", "ns"),
    [("/", "/"), ("", "/"), ("gu2", "/gu2"), ("/gu2/", "/gu2"), ("/site_a/gu_2", "/site_a/gu_2")],
)
def test_a_namespace_is_made_fully_qualified(given, ns):
    assert itf.check_namespace(given) == ns


@pytest.mark.parametrize("bad", ["/gu 2", "/2gu", "/gu//2", "/gu-2"])
def test_a_bad_namespace_is_refused_naming_it(bad):
    with pytest.raises(ValueError, match="namespace"):
        itf.check_namespace(bad)


def test_qualified_names_and_the_launch_arguments():
    assert itf.qualified(itf.DRUMS, "/") == "/gu/drums"
    assert itf.qualified(itf.DRUMS, "/gu2") == "/gu2/gu/drums"
    assert itf.qualified(itf.CLOCK, "/gu2") == "/gu2/clock"  # remapped into the unit
    assert itf.qualified(itf.DIAGNOSTICS, "/gu2") == "/diagnostics"
    assert itf.namespace_args("/") == []
    assert itf.namespace_args("/gu2") == ["-r", "__ns:=/gu2", "-r", "/clock:=/gu2/clock"]
    assert itf.status_name("sim_node", "/") == "kite_gu/sim_node"  # as before namespaces
    assert itf.status_name("sim_node", "/gu2") == "kite_gu/gu2/sim_node"


def test_which_unit_a_topic_belongs_to_and_what_a_recorder_takes():
    assert itf.unit_namespace("/gu/drums") == "/"
    assert itf.unit_namespace("/gu2/gu/drums") == "/gu2"
    assert itf.unit_namespace("/a/b/sim/state") == "/a/b"
    assert itf.unit_namespace("/gu2/clock") == "/gu2"
    assert itf.unit_namespace("/clock") == "/"
    assert itf.unit_namespace("/diagnostics") is None
    assert itf.unit_namespace("/camera/image") is None
    # the root recorder: all but another unit's; a namespaced one: its own and the global ones
    assert itf.in_unit("/gu/drums", "/") and itf.in_unit("/camera/image", "/")
    assert not itf.in_unit("/gu2/gu/drums", "/") and not itf.in_unit("/gu2/clock", "/")
    assert itf.in_unit("/gu2/gu/drums", "/gu2") and itf.in_unit("/diagnostics", "/gu2")
    assert not itf.in_unit("/gu/drums", "/gu2") and not itf.in_unit("/gu22/gu/drums", "/gu2")
    assert itf.local_name("/gu2/gu/drums", "/gu2") == "/gu/drums"
    assert itf.local_name("/gu2/clock", "/gu2") == "/clock"
    assert itf.local_name("/diagnostics", "/gu2") == "/diagnostics"


def test_a_bags_unit_is_found_and_read_under_the_contracts_names():
    names = UnitNames()
    got = [names.local(t) for t in ("/diagnostics", "/gu2/clock", "/gu2/gu/drums", "/rosout")]
    assert got == ["/diagnostics", "/clock", "/gu/drums", "/rosout"]
    assert names.check(Path("bag")) == "/gu2"
    root = UnitNames()
    assert root.local("/gu/drums") == "/gu/drums" and root.check(Path("bag")) == "/"
    assert UnitNames().check(Path("bag")) == "/"  # no unit topic at all


def test_a_bag_of_two_units_needs_the_one_named():
    names = UnitNames()
    names.local("/gu/drums")
    assert names.local("/gu2/gu/drums") is None  # not the unit read: left out
    with pytest.raises(kbag.BagError, match=r"2 ground units \(/, /gu2\)"):
        names.check(Path("bag"))
    chosen = UnitNames("/gu2")
    assert chosen.local("/gu/drums") is None  # the root unit's, not chosen ...
    assert chosen.local("/gu2/gu/drums") == "/gu/drums"
    assert chosen.check(Path("bag")) == "/gu2"
