"""The closed loop's fast paths give the same numbers, bit for bit, as the plain formulas.

* ``records.builder``: the same frozen dataclass instance as the constructor;
* ``CAFilter.predict_update`` / ``predict_update_rate`` (one call per sample, gains reused once
  the covariance has settled on its floating-point fixed point) against ``predict`` +
  ``update_value`` (+ ``update_rate``), through a settled stretch, a change of the sample
  interval, a restart and the azimuth wrap;
* ``WindField``: turbulence drawn in blocks against the Gauss-Markov update with three fresh
  normals per step in numpy, as it was written before.
"""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np
import pytest

from kite_gu.core import model as m
from kite_gu.core.control import ControlOutput
from kite_gu.core.estimator import CAFilter, Estimate
from kite_gu.core.params import WindParams
from kite_gu.core.records import builder
from kite_gu.core.reeling import ReelingOutput, SpeedControl
from kite_gu.core.sensors import DrumSample, LineAngleSample, Measurements
from kite_gu.core.simulator import Commands, Truth
from kite_gu.core.wind import WindField


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def same(a: CAFilter, b: CAFilter) -> bool:
    names = ("t", "x", "v", "a", "p00", "p01", "p02", "p11", "p12", "p22")
    return all(bits(getattr(a, n)) == bits(getattr(b, n)) for n in names)


@pytest.mark.parametrize(
    "cls",
    [Truth, Estimate, ControlOutput, ReelingOutput, LineAngleSample, DrumSample, Measurements],
)
def test_builder_makes_the_same_frozen_instance(cls: type) -> None:
    fields = dataclasses.fields(cls)
    values = [float(i) + 0.5 for i in range(len(fields))]
    obj = builder(cls)(*values)
    assert type(obj) is cls
    assert obj == cls(*values) and hash(obj) == hash(cls(*values))
    assert [getattr(obj, f.name) for f in fields] == values
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(obj, fields[0].name, 1.0)


def test_builder_refuses_what_it_cannot_build() -> None:
    assert builder(Commands)(1.0, 2.0) == Commands(1.0, 2.0)
    with pytest.raises(TypeError, match="not a frozen dataclass"):
        builder(SpeedControl)


def _drive(f: CAFilter, g: CAFilter, times: list[float], rate: bool) -> int:
    """Step ``f`` with the plain methods and ``g`` with the fused one; count memo uses."""
    uses = 0
    for k, t in enumerate(times):
        z = 3.0 * math.sin(0.7 * t) + 0.01 * math.cos(37.0 * k)  # crosses +-pi when angular
        zr = 2.1 * math.cos(0.7 * t)
        f.predict(t)
        f.update_value(z, 1e-4)
        if rate:
            f.update_rate(zr, 4e-4)
            uses += g._memo is not None
            g.predict_update_rate(t, z, 1e-4, zr, 4e-4)
        else:
            uses += g._memo is not None
            g.predict_update(t, z, 1e-4)
        assert same(f, g), (k, t)
    return uses


@pytest.mark.parametrize(("angular", "rate"), [(True, False), (False, False), (False, True)])
def test_fused_filter_step_equals_the_plain_methods(angular: bool, rate: bool) -> None:
    f = CAFilter(20.0, 0.5, 2.0, angular)
    g = CAFilter(20.0, 0.5, 2.0, angular)
    for h in (f, g):
        h.start(0.0, 0.3, 1e-4)
    t = 0.0
    times = []
    for _ in range(2500):  # sim time as the runner accumulates it: dt varies in the last bits
        t += 0.01
        times.append(t)
    settled = _drive(f, g, times, rate)
    assert settled > 1200  # the gains were reused for most samples
    # another interval, a repeated stamp (no prediction) and a gap
    t2 = times[-1]
    more = [t2 + 0.005 * k for k in range(1, 400)] + [t2 + 1.995, t2 + 1.995, t2 + 2.5]
    _drive(f, g, more, rate)
    # a restart drops the memo, and the plain methods and the fused one agree from there
    for h in (f, g):
        h.start(10.0, -0.2, 1e-4)
    assert g._memo is None
    _drive(f, g, [10.0 + 0.01 * k for k in range(1, 600)], rate)


def test_block_drawn_turbulence_equals_per_step_draws() -> None:
    p = WindParams(speed=8.0, turbulence_intensity=0.15, vertical_turbulence_ratio=0.4)
    field = WindField(p, np.random.default_rng(42))
    rng = np.random.default_rng(42)
    sigma = p.turbulence_intensity * np.array([1.0, 1.0, p.vertical_turbulence_ratio])
    turb = sigma * rng.standard_normal(3)
    t = 0.0
    for k in range(2000):  # more than one block of normals
        dt = 0.01 if k % 700 else 0.05
        a = math.exp(-dt / p.turbulence_time_constant)
        turb = a * turb + sigma * math.sqrt(1.0 - a * a) * rng.standard_normal(3)
        vec = field.advance(t, dt)
        t += dt
        assert vec[m.W_TU : m.W_TW + 1].tobytes() == turb.tobytes(), k
        assert vec[m.W_SPEED] == 8.0
