"""State estimator of the ground unit: filtered angles, line length, their rates, velocity
angles and the wind at the wing, from the ground sensors only.

Data flow (one :meth:`Estimator.update` per control step, time stamps as arguments, no clock):

1. Input validation: a sample is used only if all its numbers are finite, its stamp is not
   older than the previous sample of the same input and not later than the update time ``t``.
   Rejected samples never reach a filter; they are listed in :attr:`Estimate.rejected`. An input
   whose last good sample is older than its timeout is *stale*: its health flag is ``False``,
   its outputs are held (not extrapolated) and, if the configuration needs it, ``valid`` is
   ``False``. When samples return after a stale gap, that input's filter restarts from them.
2. Kinematic filters that need no wing parameters (in the spirit of FHBK12): one Kalman filter on
   a constant-acceleration model (white jerk) for each of ``phi``, ``theta`` and ``r``. The line
   length filter fuses the main-drum encoder's length and reel-out speed.
3. Velocity angle ``gamma`` (``eqn:Gamma``) and regularized velocity angle ``gamma_r``
   (``eqn:Gamma_reg``) from the filtered states and the current wind direction estimate.
4. Wind direction and speed at the wing, two ways: from the anemometer (vector low-pass, power
   shear law to the wing height), and from traction-phase line force and position, by a
   sliding-window least-squares fit of the traction force model ``eqn:CWTFmodel``.

Why constant acceleration and not constant velocity: in crosswind figure-eights the angular rates
change sign every few seconds (accelerations of order 0.5 rad/s^2). A constant-velocity filter
tracks a ramp in the rate only with a lag ``~ a / omega_f`` (its bandwidth ``omega_f``), which is
a bias in ``gamma`` exactly in the turns; the constant-acceleration model follows a constant
acceleration without lag, and its white-jerk noise lets the acceleration itself wander. The
price is one more state, which is cheap in closed form (plain floats, no numpy).

References
----------
Zgraggen, Fagiano, Morari, "Automatic Retraction and Full Cycle Operation for a Class of
Airborne Wind Energy Generators", IEEE TCST 2016 (``eqn:Gamma``, ``eqn:Gamma_reg``,
``eqn:CWTFmodel``, ``ssec:Velocity_Angle_Based_Retraction``).
Fagiano, Huynh, Bamieh, Khammash, "On sensor fusion for airborne wind energy systems",
IEEE TCST 2014 (FHBK12): kinematic filters without wing parameters.
Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and Navigation", 2001,
sec. 6.2.3: discretized continuous white-noise jerk model.

Modules
-------
:mod:`.filters` (the constant-acceleration Kalman filter), :mod:`.traction_wind` (the wind from
the traction force, ``eqn:CWTFmodel``) and :mod:`.fusion` (:class:`Estimator` and its output
:class:`Estimate`: input validation, wind sources, ``eqn:Gamma``, ``eqn:Gamma_reg``). Every
public name is importable from ``kite_gu.core.estimator`` itself.
"""

from __future__ import annotations

from ..params import EstimatorParams
from .filters import CAFilter
from .fusion import Estimate, Estimator
from .traction_wind import TractionWindFit

__all__ = ["CAFilter", "Estimate", "Estimator", "EstimatorParams", "TractionWindFit"]
