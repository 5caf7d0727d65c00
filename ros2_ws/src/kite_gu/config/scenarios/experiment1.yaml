# The paper's first experiment as a scenario (Zgraggen, Fagiano, Morari, fig:Exp_PwrCycle_GAreg):
# power cycles with the regularized velocity-angle retraction (eqn:GA_Ref_Retract,
# eqn:VelocityAngleCtrlLaw) in about 4.6 m/s of wind at the anemometer (about 5 m above the
# ground), blowing towards phi_W = -0.4 rad (fig:Exp_PHTHTraj_PwrCycle_GAreg), the default wing.
#
# A SystemParams file (missing keys keep their defaults), usable as it is:
#   scripts/run.sh --params ros2_ws/src/kite_gu/config/scenarios/experiment1.yaml
#   scripts/full_cycle.sh --params ros2_ws/src/kite_gu/config/scenarios/experiment1.yaml
# and flown by the paper reproduction (kite_gu.apps.reproduce, claims experiment1.*).
#
# Real-field conditions: a sheared wind (power law, exponent 0.14 over open land) and turbulence
# of intensity 0.1. Both are part of the simulated world only (the wind section, hidden from the
# ground unit): the estimator keeps its own defaults and measures the wind where the wing flies.
# The simulated launch starts downwind (sim.initial.phi = wind.direction), as --wind-direction
# sets it.
wind:
  speed: 4.6
  direction: -0.4
  shear_exponent: 0.14
  turbulence_intensity: 0.1
sim:
  initial:
    phi: -0.4
control:
  retraction:
    controller: velocity_angle
