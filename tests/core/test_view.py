"""kite_gu.core.view: the live view's geometry in frame G, against hand-computed values and
the model's own wing position (eqn:WingPos)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kite_gu.core import view
from kite_gu.core.frames import wing_position


def test_the_border_is_perpendicular_to_the_wind_at_the_line_length():
    phi_w, r = 0.4, 120.0
    b = view.border(phi_w, r)
    wind = np.array([math.cos(phi_w), math.sin(phi_w), 0.0])
    assert np.allclose(np.linalg.norm(b, axis=1), r)
    assert np.allclose(b @ wind, 0.0, atol=1e-9)
    assert np.all(b[:, 2] >= -1e-9)
    # from the ground at phi_W + pi/2 over the zenith to the ground at phi_W - pi/2
    assert np.allclose(b[0], wing_position(0.0, phi_w + 0.5 * math.pi, r))
    assert np.allclose(b[len(b) // 2], [0.0, 0.0, r])
    assert np.allclose(b[-1], wing_position(0.0, phi_w - 0.5 * math.pi, r), atol=1e-9)


def test_the_wing_velocity_is_the_derivative_of_its_position():
    theta, phi, r = 0.6, -0.3, 80.0
    rates = (0.2, -0.5, 1.5)
    h = 1e-6
    p0 = wing_position(theta, phi, r)
    p1 = wing_position(theta + h * rates[0], phi + h * rates[1], r + h * rates[2])
    assert np.allclose(view.wing_velocity(theta, phi, r, *rates), (p1 - p0) / h, atol=1e-4)


def test_a_scene_by_hand():
    # wing straight downwind at 45 degrees, 100 m, moving up at 0.1 rad/s; wind 5 m/s towards
    # azimuth 0; target at azimuth 0.3, elevation 0.5
    sc = view.scene(math.pi / 4, 0.0, 100.0, (0.1, 0.0, 0.0), 0.0, 5.0, (0.3, 0.5), None, 2.0)
    s = math.sqrt(0.5)
    assert np.allclose(sc.wing, [100 * s, 0.0, 100 * s])
    assert np.allclose(sc.heading, [-s, 0.0, s])  # e_theta: up and back towards the unit
    assert np.allclose(sc.wind_to, 0.0) and np.allclose(sc.wind_from, [-10.0, 0.0, 0.0])
    assert np.allclose(sc.target, wing_position(0.5, 0.3, 100.0))
    assert sc.theta_ref is None


def test_missing_values_draw_nothing_rather_than_nan():
    sc = view.scene(0.5, 0.1, 60.0, (0.0, 0.0, 0.0), 0.2, math.nan, (math.nan, 0.5), math.nan)
    assert sc.target is None and sc.theta_ref is None
    assert np.allclose(sc.heading, 0.0)  # not moving: no direction
    assert np.linalg.norm(sc.wind_from) == pytest.approx(1.0)  # a unit arrow, no speed known
    ref = view.scene(0.5, 0.1, 60.0, (0.0, 0.0, 0.0), 0.2, 4.0, None, 0.3).theta_ref
    assert ref is not None and np.allclose(np.arcsin(ref[:, 2] / 60.0), 0.3)
