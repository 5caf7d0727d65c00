"""The simulated sensors (``kite_gu.core.sensors``): line angles, drum encoders, load cell,
anemometer: noise, biases and sample rates.
"""

from __future__ import annotations

import math

from .schema import param, record, sub


@record
class LineAngleSensorParams:
    noise_std: float = param(0.0035, "rad", "white noise std on phi and theta (0.2 deg)", 0.0)
    bias_phi: float = param(0.0, "rad", "constant bias on phi", -0.5, 0.5)
    bias_theta: float = param(0.0, "rad", "constant bias on theta", -0.5, 0.5)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class EncoderParams:
    length_noise_std: float = param(0.002, "m", "white noise std on each line length", 0.0)
    speed_noise_std: float = param(0.02, "m/s", "white noise std on each line speed", 0.0)
    length_bias: float = param(0.0, "m", "constant bias on each line length", -10.0, 10.0)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class LoadCellParams:
    noise_std: float = param(5.0, "N", "white noise std on the main line force", 0.0)
    bias: float = param(0.0, "N", "constant bias", -1000.0, 1000.0)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class AnemometerParams:
    height: float = param(
        5.0, "m", "mounting height", 0.1, 100.0, source="paper, fig:GS1_front (about 5 m)"
    )
    speed_noise_std: float = param(0.1, "m/s", "white noise std on the speed", 0.0)
    direction_noise_std: float = param(0.03, "rad", "white noise std on the direction", 0.0)
    speed_bias: float = param(0.0, "m/s", "constant speed bias", -10.0, 10.0)
    direction_bias: float = param(0.0, "rad", "constant direction bias", -math.pi, math.pi)
    rate_hz: float = param(10.0, "Hz", "sample rate", 0.0, 1000.0, lo_open=True)


@record
class SensorParams:
    line_angle: LineAngleSensorParams = sub(LineAngleSensorParams)
    encoders: EncoderParams = sub(EncoderParams)
    load_cell: LoadCellParams = sub(LoadCellParams)
    anemometer: AnemometerParams = sub(AnemometerParams)
