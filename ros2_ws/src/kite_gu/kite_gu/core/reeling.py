"""Reeling laws of the main drum (``ssec:Retr_Reeling``).

:class:`SpeedControl` holds a reel-out speed with the measured line force as feed-forward and a
proportional speed loop: ``T_m = r_d F + k_v r_d (l_dot - l_dot_ref)``. The paper's sweeps over
the reel-in speed need such a speed-controlled reel-in; with ``l_dot_ref = 0`` it holds the line.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SpeedControl:
    """Speed controller of the main drum.

    Parameters
    ----------
    drum_radius : float
        ``r_d`` [m]
    gain : float
        speed feedback gain ``k_v`` [N s/m]: line-force equivalent per m/s of speed error.
    """

    drum_radius: float
    gain: float = 400.0

    def __post_init__(self) -> None:
        if not self.drum_radius > 0.0:
            raise ValueError(f"drum_radius must be > 0 m, got {self.drum_radius!r}")
        if not self.gain > 0.0:
            raise ValueError(f"gain must be > 0 N s/m, got {self.gain!r}")

    def torque(self, speed: float, speed_ref: float, force: float) -> float:
        """Motor torque [N m] (``> 0`` pulls in) for the measured reel-out ``speed`` [m/s] and
        line ``force`` [N]."""
        return self.drum_radius * (max(force, 0.0) + self.gain * (speed - speed_ref))
