"""Whether a bag holds every message of its run (kite_gu.analysis.completeness), and the
controller's rules for its latched reel-in topics (kite_gu.ros.latched): the committed
reference bag is complete, and copies of it with one message taken out, repeated or changed
are found out, with where."""

from __future__ import annotations

import math
from pathlib import Path

import bagcopy
import pytest

from kite_gu.analysis import completeness
from kite_gu.ros import interface as itf
from kite_gu.ros import latched

REF_BAG = Path(__file__).resolve().parents[2] / "bags" / "reference" / "bag"
needs_ref = pytest.mark.skipif(
    not (REF_BAG / "metadata.yaml").is_file(), reason=f"the reference bag {REF_BAG} is not there"
)
NAN = math.nan


# ------------------------------------------------------------------------------- the rules
def test_the_scale_is_published_on_every_change():
    rule = latched.scale_changed
    assert rule(NAN, 1.0) and rule(1.0, 0.5) and rule(0.5, 0.5 + 1e-12)
    assert not rule(1.0, 1.0) and not rule(NAN, NAN)
    assert rule(1.0, NAN)  # a scale that becomes unknown is said


def test_the_speed_is_published_from_one_millimetre_per_second_on_never_unknown():
    rule = latched.speed_changed
    assert rule(NAN, 2.0)  # the first one
    assert rule(2.0, 2.0011) and rule(2.0, 1.9989)  # 1 mm/s (the resolution) or more
    assert not rule(2.0, 2.0009) and not rule(2.0, 1.9991)
    assert not rule(2.0, NAN) and not rule(NAN, NAN)  # not scheduled: nothing said


def test_a_latch_publishes_what_its_rule_says():
    values = [NAN, 2.0, 2.0004, 2.0008, 2.0012, 2.5, NAN, 2.5]
    assert latched.published(values, latched.speed_changed) == [2.0, 2.0012, 2.5]
    latch = latched.Latch(latched.speed_changed)
    assert [latch.offer(v) for v in values] == [False, True, False, False, True, True, False, False]
    assert latch.last == 2.5
    # against the last published value, not the last offered: a slow drift is said
    assert latched.published([1.0, 1.0006, 1.0012], latched.speed_changed) == [1.0, 1.0012]


# ------------------------------------------------------------------------------- the check
def _copy(dst: Path, edit) -> Path:
    """A copy of the reference bag whose messages are ``edit(topic, k, raw)`` (``k``: the
    message's index on its topic; a list of raw messages to write in its place)."""
    return bagcopy.copy_bag(REF_BAG, dst, edit)


@pytest.fixture(scope="module")
def reference():
    return completeness.check(REF_BAG)


@needs_ref
def test_the_reference_bag_is_complete(reference):
    r = reference
    assert r["complete"] and r["steps"] > 6000 and not r["truncated"]
    assert set(r["topics"]) == set(completeness.STEP_TOPICS)
    for t in r["topics"].values():
        assert t["messages"] >= r["steps"] and t["missing_steps"] == t["repeated_steps"] == 0
    # the ramps of the transition and the speed schedule: many changes, each recorded once
    scale, speed = (r["latched"][t] for t in (itf.REEL_IN_SCALE, itf.REEL_IN_SPEED))
    assert scale["published"] > 1000 and speed["published"] > 200
    for t in (scale, speed):
        assert t["recorded"] - t["published"] <= completeness.IN_FLIGHT  # the last steps'
        assert t["lost"] == t["unexpected"] == 0
    assert "(complete)" in completeness.summary(r)


@needs_ref
def test_a_lost_latched_change_is_found_with_its_place(tmp_path, reference):
    def drop(topic, k, raw):
        return [] if (topic, k) == (itf.REEL_IN_SCALE, 500) else [raw]

    r = completeness.check(_copy(tmp_path / "b", drop))
    assert not r["complete"]
    assert r["latched"][itf.REEL_IN_SCALE]["lost"] == 1
    assert r["latched"][itf.REEL_IN_SCALE]["first_lost"] == 500
    assert r["latched"][itf.REEL_IN_SPEED] == reference["latched"][itf.REEL_IN_SPEED]
    assert r["topics"] == reference["topics"]  # the steps are all there
    assert "1 lost, 0 unexpected (NOT complete)" in completeness.summary(r)


@needs_ref
def test_a_repeated_or_changed_latched_value_is_unexpected(tmp_path):
    def twice(topic, k, raw):
        return [raw, raw] if (topic, k) == (itf.REEL_IN_SPEED, 100) else [raw]

    r = completeness.check(_copy(tmp_path / "twice", twice))
    assert (r["latched"][itf.REEL_IN_SPEED]["unexpected"], r["complete"]) == (1, False)

    def changed(topic, k, raw):  # the value's last byte flipped
        return [raw[:-1] + bytes([raw[-1] ^ 1])] if (topic, k) == (itf.REEL_IN_SPEED, 7) else [raw]

    r = completeness.check(_copy(tmp_path / "changed", changed))
    s = r["latched"][itf.REEL_IN_SPEED]
    assert (s["lost"], s["unexpected"], s["first_lost"]) == (1, 1, 7)


@needs_ref
def test_a_value_said_again_after_the_last_change_is_unexpected(tmp_path, reference):
    """As a controller restarted after the last change does: the same value once more."""
    last = reference["latched"][itf.REEL_IN_SCALE]["recorded"] - 1

    def again(topic, k, raw):
        return [raw, raw] if (topic, k) == (itf.REEL_IN_SCALE, last) else [raw]

    r = completeness.check(_copy(tmp_path / "again", again))
    s = r["latched"][itf.REEL_IN_SCALE]
    assert (s["lost"], s["unexpected"], r["complete"]) == (0, 1, False)


@needs_ref
def test_a_lost_or_repeated_step_message_is_found_with_its_time(tmp_path, reference):
    def edit(topic, k, raw):
        if (topic, k) == (itf.DRUMS, 1000):
            return []
        return [raw, raw] if (topic, k) == (itf.CONTROLLER_STATE, 2000) else [raw]

    r = completeness.check(_copy(tmp_path / "b", edit))
    assert not r["complete"]
    drums = r["topics"][itf.DRUMS]
    assert drums["missing_steps"] == 1 and 9.0 < drums["first_missing_s"] < 11.0
    assert r["topics"][itf.CONTROLLER_STATE]["repeated_steps"] == 1
    # a repeated state is counted once: the latched changes are still all there
    assert r["latched"] == reference["latched"]
    others = set(completeness.STEP_TOPICS) - {itf.DRUMS, itf.CONTROLLER_STATE}
    assert all(r["topics"][t] == reference["topics"][t] for t in others)


@needs_ref
def test_a_bag_without_the_states_cannot_have_its_changes_checked(tmp_path):
    def edit(topic, k, raw):
        return [] if topic == itf.CONTROLLER_STATE else [raw]

    r = completeness.check(_copy(tmp_path / "b", edit))
    assert not r["complete"]
    assert r["topics"][itf.CONTROLLER_STATE]["missing_steps"] == r["steps"]
    assert all("unchecked" in t for t in r["latched"].values())
    assert "not checked: /controller/reel_in_scale, /controller/reel_in_speed" in (
        completeness.summary(r)
    )
