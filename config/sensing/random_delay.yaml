# Paper run A (config/paper/a_leader_only.yaml, z4* corrected) with a transport delay uniform
# in 1..10 steps (out-of-order samples discarded).
# The sensing: section is described in docs/reference/sensing.md.
name: sensing_random_delay
description: >
  Paper run A (five agents in R^2, v* = [1, 1] known to agent 1 only; Prop. 2) with
  a transport delay uniform in 1..10 steps (out-of-order samples discarded).
dimension: 2
agents: 5
graph:
  # [head, tail]: z_k = x_head - x_tail (the +1 entry of column k of the paper's B is the head)
  edges: [[2, 1], [3, 2], [4, 2], [4, 3], [5, 3], [5, 4]]
formation:
  z_star: [[0, 2], [1, "sqrt(3)"], [2, 0], [1, "-sqrt(3)"], [1, "-2 - sqrt(3)"], [0, -2]]
initial:
  x: [[0.5, -0.5], [0.5, 1], [1, 0.5], [0.8, 0], [1.1, 0]]
  xi: 0
plant: {model: linear, a: 1, b: 1}            # f(xi) = -xi, g = I_2, h(xi) = xi
reference_velocity:
  known_to: leader
  leader: 1
  Phi: {zeros: [2, 2]}
  Gamma: {eye: 2}
  G: {eye: 2}
  w0: [1, 1]
  eta0: 0                                      # eta_i(0) = 0, i = 2..5
controller: {variant: plain}
time: {dt: 0.001, duration: 30}
sensing:
  seed: 1
  default:
    delay: {min: 1, max: 10}
