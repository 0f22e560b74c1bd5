"""The paper's experiment set-ups, in one place: what the experiments (:mod:`snake_gym.experiments`,
``scripts/paper_experiments.py``) and the environments (:mod:`snake_gym.envs`) both build.

Lengths in m, times in s, spatial frequency in rad/joint.
"""

#: The pole diameters of the paper's experiment IV-A.
PAPER_POLE_DIAMETERS_M = (0.05, 0.075, 0.10, 0.15)

#: Spatial frequency the diameter changes are climbed at (curvature compliance adapts only A, so one nu must
#: wrap both diameters).  With the default modules, at placement phase 0 ``helix_for_pole`` reaches the 5 cm
#: pole within the +-pi/2 joint range only for nu >= 0.36 and the 10 cm pole only for nu <= 0.39 (printed by
#: ``scripts/paper_experiments.py``).  At 0.38 the 5 cm pole cannot be wrapped at 2 of the 12 start phases the
#: environments draw (it would need A > pi/2); at 0.385 both diameters are wrapped at all 12 (10 cm at
#: A = 0.815-0.851, 5 cm at 1.48-1.57).  The narrowing under the paper's controllers ends within 0.01 m of the
#: 0.38 runs.
TRANSITION_NU = 0.385
#: Height where the diameter starts to change, above the robot's placement span.
TRANSITION_STEP_M = 1.15
#: Height of the robot's lowest point at placement below a diameter change.
TRANSITION_START_HEIGHT_M = 0.3
#: Length of the gradual taper.
TAPER_LENGTH_M = 0.5

#: When the hand closes and how long it holds in experiment IV-B (the paper held its robot for about 3 s).
HOLD_START_S, HOLD_DURATION_S = 4.0, 3.0
