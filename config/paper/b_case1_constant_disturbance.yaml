# Paper run B (Sec. 6, Figs. 7-8): Case I of Sec. 4 (Cor. 1): constant v* = [1 1] known only
# to the leader, constant matched disturbances d_i = w^d_i = [i, i+3], rejected by the
# internal model of Prop. 3 (theta' = G^d y, u = u^ - Gamma^d theta) at every agent.
#
# Corrected from the printed text:
# - z4* = [1, -sqrt3] instead of the printed [1, sqrt3] (see a_leader_only.yaml: the printed
#   value leaves the cycles 2-3-4 and 3-4-5 open).
# - xi(0) is not stated: we take 0. theta_i(0) is not stated: we take 0.
name: paper_b_case1_constant_disturbance
description: >
  Run A plus constant disturbances w^d_i(0) = [i, i+3], Phi^d = 0, Gamma^d = G^d = I; Cor. 1.
dimension: 2
agents: 5
graph:
  edges: [[2, 1], [3, 2], [4, 2], [4, 3], [5, 3], [5, 4]]
formation:
  z_star: [[0, 2], [1, "sqrt(3)"], [2, 0], [1, "-sqrt(3)"], [1, "-2 - sqrt(3)"], [0, -2]]
initial:
  x: [[0.5, -0.5], [0.5, 1], [1, 0.5], [0.8, 0], [1.1, 0]]
  xi: 0
plant: {model: linear, a: 1, b: 1}
reference_velocity:
  known_to: leader
  leader: 1
  Phi: {zeros: [2, 2]}
  Gamma: {eye: 2}
  G: {eye: 2}
  w0: [1, 1]
  eta0: 0
disturbance:
  Phi: {zeros: [2, 2]}
  Gamma: {eye: 2}
  G: {eye: 2}
  theta0: 0
  per_agent:
    1: {w0: [1, 4]}
    2: {w0: [2, 5]}
    3: {w0: [3, 6]}
    4: {w0: [4, 7]}
    5: {w0: [5, 8]}
controller: {variant: internal_model}
time: {dt: 0.001, duration: 30}
