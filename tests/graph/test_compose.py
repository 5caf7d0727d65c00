"""--compose: the estimator, controller and reeling in one container process
(kite_gu.apps.container) fly the run the separate processes fly, message for message."""

from __future__ import annotations

from rosutil import assert_same_bags, fly_short

from kite_gu.graph import topology


def test_the_container_flies_the_same_run_as_the_separate_nodes(tmp_path, plain_short_run):
    plain, separate = plain_short_run
    bag, seen = fly_short(tmp_path / "composed", compose=True)
    contained = set(topology.CONTAINED)
    assert contained <= set(separate) and "container" not in separate
    assert set(seen) == set(separate) - contained | {"container"}  # one process for the three
    assert_same_bags(plain, bag)  # the three nodes report as themselves on /diagnostics too
