"""What the elevation controller is designed with (``eqn:K_statefeedback``): its setup from
the configuration (:class:`ElevationDesign`, :func:`design_elevation`: fixed or scheduled
gains, the integral gain) and the nominal masses (:class:`NominalMasses`) that the laws'
feed-forward and gain schedule, and the certificate, take the plant gain with.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import laws
from ..params import SystemParams


@dataclass(frozen=True)
class ElevationDesign:
    """How the elevation controller is set up (left side; mirrored on the right).

    ``schedule = "scheduled"``: ``K = kappa / C_hat`` with ``C_hat`` the plant gain of
    Proposition 1 from the measured line force (:func:`kite_gu.core.laws.measured_elevation_gain`),
    so ``C K`` stays near ``kappa`` at any wind and line length; ``"fixed"``: ``K = k``.
    ``k`` holds the fixed gains ``K > 0`` [m/rad, m s/rad] (this model's sign) and ``kappa`` the
    normalized ones [1/s^2, 1/s]; ``kappa_i`` [1/s^3] the integral gain on ``theta_ref - theta``
    (normalized like ``kappa`` with either schedule: ``delta_I' = -(kappa_i / C_hat) (theta_ref
    - theta)``), 0 for none.
    """

    schedule: str
    k: tuple[float, float]
    kappa: tuple[float, float]
    kappa_i: float
    note: str = ""


def design_elevation(params: SystemParams) -> ElevationDesign:
    """The elevation controller's setup from the configuration (no wind: nothing of the
    simulated world is read; see :class:`ElevationDesign`)."""
    rp = params.control.retraction
    sign = -1.0 if rp.k_sf_convention == "printed" else 1.0
    k = (sign * rp.k_sf[0], sign * rp.k_sf[1])
    kappa = (rp.scheduled_gains[0], rp.scheduled_gains[1])
    note = (
        f"K = kappa / C_hat, kappa = [{kappa[0]:g}, {kappa[1]:g}], kappa_i = {rp.integral_gain:g}"
        if rp.elevation_gains == "scheduled"
        else f"K = [{k[0]:g}, {k[1]:g}] (fixed), kappa_i = {rp.integral_gain:g}"
    )
    return ElevationDesign(rp.elevation_gains, k, kappa, rp.integral_gain, note)


class NominalMasses:
    """Masses of the nominal model at line length ``r``: the inertia ``m_i`` of
    ``eqn:THdd_dyn`` and the weight-carrying ``m_g`` (the wing and the lines' shares, as in
    ``docs/model.md``) [kg]. The ground unit knows the wing and lines it flies."""

    def __init__(self, params: SystemParams):
        w, t = params.wing, params.tether
        self.m = w.mass
        self.per_m = laws.line_mass(t.n_lines, t.density, t.diameter, 1.0)
        self.fi, self.fg = t.inertia_mass_fraction, t.gravity_mass_fraction
        self.span = w.span
        self.g = params.environment.gravity

    def inertia(self, r: float) -> float:
        return self.m + self.fi * self.per_m * r

    def gravity(self, r: float) -> float:
        return self.m + self.fg * self.per_m * r
