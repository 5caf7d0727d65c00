"""LatencyTracker: hand-computed latencies, first answer only, ring and sample bounds."""

import math

import pytest

from kite_gu.ros.latency import LatencyTracker

DT = 10_000_000  # 10 ms in ns


def test_latency_is_arrival_minus_send_for_the_first_answer_only():
    lat = LatencyTracker(DT)
    lat.sent(5 * DT, 100.000)
    lat.sent(6 * DT, 100.010)
    assert lat.arrived(5 * DT, 100.0012) == pytest.approx(0.0012, abs=1e-12)
    assert lat.arrived(5 * DT, 100.0030) is None  # a second command for the same step
    assert lat.arrived(6 * DT, 100.0135) == pytest.approx(0.0035, abs=1e-12)
    assert lat.arrived(7 * DT, 100.02) is None  # never sent
    s = lat.summary()
    assert s["n"] == 2 and lat.count == 2
    assert s["p50_ms"] == pytest.approx(2.35)  # midpoint of 1.2 and 3.5 ms
    assert s["max_ms"] == pytest.approx(3.5)
    assert s["p99_ms"] == pytest.approx(1.2 + 0.99 * (3.5 - 1.2))


def test_a_step_overwritten_in_the_ring_is_not_matched():
    lat = LatencyTracker(DT, ring=4)
    lat.sent(1 * DT, 0.0)
    lat.sent(5 * DT, 1.0)  # same slot as step 1
    assert lat.arrived(1 * DT, 1.5) is None
    assert lat.arrived(5 * DT, 1.5) == pytest.approx(0.5)


def test_samples_are_bounded_but_counted():
    lat = LatencyTracker(DT, keep=10)
    for k in range(100):
        lat.sent(k * DT, k * 0.01)
        lat.arrived(k * DT, k * 0.01 + (0.001 if k < 90 else 0.002))
    assert lat.count == 100 and len(lat.samples) == 10
    assert lat.summary()["p50_ms"] == pytest.approx(2.0)  # only the last ten are kept


def test_empty_summary_and_bad_arguments():
    s = LatencyTracker(DT).summary()
    assert s["n"] == 0 and math.isnan(s["p50_ms"]) and math.isnan(s["p99_ms"])
    with pytest.raises(ValueError, match="dt_ns"):
        LatencyTracker(0)
    with pytest.raises(ValueError, match="ring"):
        LatencyTracker(DT, ring=0)
