# The paper's second experiment as a scenario (Zgraggen, Fagiano, Morari, fig:Exp_PwrCycle_ElCtrl):
# power cycles with the elevation retraction (eqn:K_statefeedback) in about 5 m/s of wind at the
# anemometer (about 5 m above the ground), blowing towards phi_W = +0.5 rad
# (fig:Exp_PHTHTraj_PwrCycle_ElCtrl), with the wing's pitch "slightly increased" against the
# first experiment ("to decrease the traction force on the lines and the phi position overshoot
# behind the GU against the wind ... resulting in a lower efficiency of the wing").
#
# A SystemParams file (missing keys keep their defaults), usable as it is:
#   scripts/run.sh --params ros2_ws/src/kite_gu/config/scenarios/experiment2.yaml
#   scripts/full_cycle.sh --params ros2_ws/src/kite_gu/config/scenarios/experiment2.yaml
# and flown by the paper reproduction (kite_gu.apps.reproduce, claims experiment2.*).
#
# The pitch: base_pitch 1.0 deg (the default wing's -0.5 deg raised by 1.5 deg) makes the
# paper's fit of eqn:CWTFmodel (kite_gu.apps.reproduce.loyd_fit) on this scenario's traction data
# (3 cycles, sim.seed 0) give E_eq 3.20 and C_L 0.88 (the paper: 3.2 and 0.8); measured over
# base_pitch -0.5, 0.5, 1.0, 1.5, 2.0 deg: E_eq 3.70, 3.38, 3.20, 2.87, 2.64. The wing is the
# ground unit's too (its reel-in table and elevation design follow the pitch).
#
# Real-field conditions: a sheared wind (power law, exponent 0.14 over open land) and turbulence
# of intensity 0.1. Both are part of the simulated world only (the wind section, hidden from the
# ground unit): the estimator keeps its own defaults and measures the wind where the wing flies.
# The simulated launch starts downwind (sim.initial.phi = wind.direction), as --wind-direction
# sets it.
wing:
  base_pitch: 0.017453292519943295  # 1.0 deg
wind:
  speed: 5.0
  direction: 0.5
  shear_exponent: 0.14
  turbulence_intensity: 0.1
sim:
  initial:
    phi: 0.5
control:
  retraction:
    controller: elevation
