# Paper run D (Sec. 6, Figs. 12-13): the Sec. 5 observer-based design. Constant v* = [1 1]
# known only to the leader; every agent's disturbance is a constant plus a harmonic of
# frequency 2 per axis; xi' = -30 xi + 10 (u + d), H_i = 50 I.
#
# Corrected from the printed text:
# - z4* = [1, -sqrt3] instead of the printed [1, sqrt3] (see a_leader_only.yaml).
# - The "rephrased" controller at the end of Sec. 5 writes the observer input as
#   g (-(B (x) I) sign z~ + Gamma^d theta). The derivation and the error system (eq.
#   est.err.var) need g (u + Gamma^d theta) = g (-(B (x) I) sign z~): the printed
#   "+ Gamma^d theta" is a typo. binform_agent.rejection implements g (u + Gamma^d theta)
#   with the applied u = u^ - Gamma^d theta.
# - xi(0), theta_i(0) and xi^_i(0) are not stated: we take 0.
name: paper_d_sec5_observer
description: >
  Leader-only v* = [1, 1]; Phi^d_i = I_2 (x) [[0,0,0],[0,0,2],[0,-2,0]], w^d_i(0) = 0.1;
  f(xi) = -30 xi, g = 10 I, H = 50 I; Sec. 5 observer.
dimension: 2
agents: 5
graph:
  edges: [[2, 1], [3, 2], [4, 2], [4, 3], [5, 3], [5, 4]]
formation:
  z_star: [[0, 2], [1, "sqrt(3)"], [2, 0], [1, "-sqrt(3)"], [1, "-2 - sqrt(3)"], [0, -2]]
initial:
  x: [[0.5, -0.5], [0.5, 1], [1, 0.5], [0.8, 0], [1.1, 0]]
  xi: 0
plant: {model: linear, a: 30, b: 10}
reference_velocity:
  known_to: leader
  leader: 1
  Phi: {zeros: [2, 2]}
  Gamma: {eye: 2}
  G: {eye: 2}
  w0: [1, 1]
  eta0: 0
disturbance:
  Phi: {kron: [{eye: 2}, [[0, 0, 0], [0, 0, 2], [0, -2, 0]]]}
  Gamma: [[0.5, 0.5, 0.5, 0, 0, 0], [0, 0, 0, 0.5, -0.5, 0.5]]
  w0: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
  theta0: 0                                    # G^d_i defaults to Gamma^d_i^T
controller:
  variant: observer
  observer_gain: 50                            # H_i = 50 I_2
  xi_hat0: 0
time: {dt: 0.001, duration: 30}
