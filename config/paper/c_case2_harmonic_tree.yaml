# Paper run C (Sec. 6, Figs. 10-11): Case II of Sec. 4 (Cor. 2): v* = [1 1] known to all
# agents, harmonic matched disturbances rejected by the Prop. 3 internal model, on a tree.
#
# Corrected from the printed text:
# - The paper says the tree B' is "obtained by removing the two last columns of B". That
#   graph is not a tree: it keeps the cycle 2-3-4 (edges 2, 3, 4) and leaves agent 5 with no
#   edge at all (disconnected). We use the spanning tree of edges 1, 2, 3, 5 of the paper's
#   graph: (1,2), (2,3), (2,4), (3,5). Cor. 2 needs a tree.
# - z* is the paper's for those edges: z1* = [0, 2], z2* = [1, sqrt3], z3* = [2, 0],
#   z5* = [1, -2-sqrt3] (on a tree every z* is feasible; these give the same pentagon).
# - xi(0) and theta_i(0) are not stated: we take 0.
name: paper_c_case2_harmonic_tree
description: >
  Known v* = [1, 1]; harmonic disturbances Phi^d_1 = I_2 (x) [[0,1],[-1,0]],
  Phi^d_2 = 2 Phi^d_1, Phi^d_3 = Phi^d_5 = Phi^d_1, Phi^d_4 = 0.5 Phi^d_1; tree of edges 1,2,3,5.
dimension: 2
agents: 5
graph:
  edges: [[2, 1], [3, 2], [4, 2], [5, 3]]
formation:
  z_star: [[0, 2], [1, "sqrt(3)"], [2, 0], [1, "-2 - sqrt(3)"]]
initial:
  x: [[0.5, -0.5], [0.5, 1], [1, 0.5], [0.8, 0], [1.1, 0]]
  xi: 0
plant: {model: linear, a: 1, b: 1}
reference_velocity:
  known_to: all
  Phi: {zeros: [2, 2]}
  Gamma: {eye: 2}
  w0: [1, 1]
disturbance:
  Phi: {kron: [{eye: 2}, [[0, 1], [-1, 0]]]}
  Gamma: [[0.5, 0.5, 0, 0], [0, 0, -0.5, 0.5]]
  w0: [0.1, 0.1, 0.1, 0.1]
  theta0: 0                                    # G^d_i defaults to Gamma^d_i^T
  per_agent:
    2: {Phi: {kron: [{eye: 2}, [[0, 2], [-2, 0]]]}}
    4: {Phi: {kron: [{eye: 2}, [[0, 0.5], [-0.5, 0]]]}}
controller: {variant: internal_model}
time: {dt: 0.001, duration: 30}
