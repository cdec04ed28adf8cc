# CMU 143_18 (sit down, get up, twice): the chair the subject sits on, where the clip sits (the
# retargeted clip's seated pelvis is at x -0.36 m, 0.57 m high, facing +x, reclined against a
# backrest). Placed and sized from the contacts of the seated frames
# (freemotion.physics.sim.Simulation.ground_lift): the seat carries the buttocks and thighs and
# ends before the knees, the backrest meets the reclined back, and the chair is narrow enough for
# the hanging arms.
format: freemotion.scene/1
type: objects
seed: 0
params:
  objects:
    - {kind: chair, name: chair, xy: [-0.38, 0.0], yaw_deg: 0,
       dims: {seat_height: 0.45, width: 0.32, depth: 0.52, back_height: 0.4}}
