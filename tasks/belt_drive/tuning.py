"""Planner tuning of the belt routing: bounds, margins, weights, grid (physics is in model.py)."""

#: Largest belt tension the plan may use [N] (the MuJoCo belt holds ~1 % stretch up to ~5 N).
F_MAX = 10.0
#: Largest table and pulley contact force [N].
F_CONTACT_MAX = 50.0
#: Hand speed bound [m/s] (the soft connect lags beyond ~0.5 m/s:
#: docs/model_and_physics.md#belt-in-mujoco).
V_MAX = 0.3
#: Hand acceleration bound per axis [m/s^2].
A_MAX = 3.0
#: Keypoint speed bound per axis [m/s] (quasi-static model: keeps keypoints from jumping).
V_KEY = 1.0
#: Hands' clearance to the pulleys [m].
HAND_MARGIN = 0.005
#: A hand over pulley 2 keeps this many belt spacings (the belt hanging from it) above the flange.
HANG_SPACINGS = 2
#: Exponent of the hands' rounded-cylinder obstacles (12 contains the rim's inflation).
HAND_EXPONENT = 12
#: Highest hand position above the table [m].
HAND_Z_MAX = 0.3
#: Clearance of the grasped strand over pulley 2 while it is carried over (model error) [m].
STRAND_MARGIN = 0.015
#: Belt [m] the default belt leaves the long side while the strand is carried over pulley 2
#: (:func:`tasks.belt_drive.scenarios.default_belt_length`; the benchmark's layouts routed from
#: 8 mm, one at -4 mm did not).
CARRY_ROOM = 0.01
#: A mid-travel belt whose carry margin (estimated from the layout's numbers) is below this is
#: replaced by the CARRY_ROOM one [m]: the estimate and the planner's check differ by < 0.5 mm
#: (1000 seeded layouts in the issue's range: x249_ym34_r22_36 estimated +0.1 mm, checked -0.0).
CARRY_MIN = 0.002
#: Height of the hands at release [m] (below pulley 2's flange).
RELEASE_Z = 0.015
#: Hands end at most this far beyond pulley 2's axis [m] (they pull the strand round it).
PULL_BACK = 0.005
#: Hands end at least this far to either side of pulley 2's axis in y [m].
RELEASE_SPREAD = 0.02
#: Complementarity gaps are in cm (forces in keypoint weights) so both sides are O(1).
GAP_SCALE = 100.0
#: Shortest phase durations [s]: "over" (subtask 1) and "wrap" (subtask 2).
DURATIONS = (1.2, 0.8)
#: Average hand speed of the geometric guess [m/s] (its cosine-eased peaks stay near V_MAX).
V_GUESS = 0.2
#: A free phase duration lies within these multiples of its guess.
DURATION_RANGE = (0.75, 1.5)
#: Grid steps [s] the routing is solved on, coarse first: the next one only if the routing
#: on the previous one did not solve. On 0.2 s (6-9 + 4 intervals) the nominal routing takes
#: 280 Ipopt iterations (1.7 s) instead of 837 (37.5 s) on 0.04 s and replays the same (wrap
#: 254 / 255 deg, ratio 2.058); of the benchmark's 10 layouts (seed 0) 9 solve on it and route
#: in MuJoCo, the 10th (x208_y102_r44_20) only on 0.04 s (infeasible on 0.24, 0.2, 0.16,
#: 0.12, 0.1 s; on 0.08 s it solves but leaves the belt off pulley 2). docs/belt_solve.md.
DT_SCHEDULE = (0.2, 0.04)
#: Grid step of :func:`tasks.belt_drive.build` by default [s] (the schedule's first).
DT = DT_SCHEDULE[0]
#: Shares of each node-to-node step of the strand's middle, back from its end, where it keeps
#: clear of pulley 2's flange too (on the 0.2 s grid it moves 4-5 cm per step).
MIDDLE_SAMPLES = (0.25, 0.5, 0.75)
#: Chord points (fractions) of the grasped strand kept out of pulley 2's core.
CHORD_POINTS = (0.25, 0.5, 0.75)
#: Cost weights: keypoint speed (per free keypoint) and belt tension (in keypoint weights).
W_KEY_SPEED, W_TENSION = 10.0, 1e-3
#: Complementarity residual and dynamics defect of an accepted plan.
TOL = 1e-6
#: Last δ of the homotopy: products <= 1e-6 = TOL. Without MIDDLE_SAMPLES the off-axis
#: layout's replay flipped with the last δ on the 0.2 s grid (1e-4 routed, 1e-5 turned pulley
#: 2 at 0.17 / 2.0, 1e-6 and 1e-7 left the belt off pulley 2, 1e-8 routed: the strand's middle
#: cut the flange between nodes); with them 1e-4 ... 1e-8 all route it alike (wrap 249-250 /
#: 245-246 deg, ratio 2.057). 1e-6 instead of 1e-8: nominal 203 iterations instead of 280.
#: 1e-4 meets the scaled residual too (3.7e-7) but its products reach 1e-4 (the spring law then
#: holds to 1.4e-6 m only).
DELTA_MIN = 1e-6
#: Ipopt iterations per homotopy step of the routing. From the geometric guess the first step
#: (δ = 1e-2) takes 190-700 iterations; at 400, 6 of the 10 benchmark layouts stopped there
#: (``scripts/benchmark_belt.py --layouts 10 --seed 0``), one of them solving in 670 at 1500.
MAX_ITER = 1500
#: Ipopt iterations per homotopy step of phase "seat" at most (it starts from a solved release).
SEAT_MAX_ITER = 400
