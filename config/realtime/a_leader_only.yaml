# Paper run A (Sec. 6, Figs. 1-3) for realtime mode, 15 s: constant reference velocity
# v* = [1 1] known only to the leader (agent 1); followers recover it with the internal
# model of Prop. 2. Lockstep runs of this file use dt = 2 ms and ignore realtime:.
#
# Corrected from the printed text:
# - z4* is printed as [1, sqrt3]. With it z* is not in range(B^T): the cycles 2-3-4 and 3-4-5
#   do not close (each misses by [0, 2 sqrt3]), so no formation satisfies it. We use
#   z4* = [1, -sqrt3], the only value that closes both cycles; the shape is then
#   x1 = (0,0), x2 = (0,2), x3 = (1, 2+sqrt3), x4 = (2,2), x5 = (2,0), every edge of length 2.
#   (printed_z_star.yaml keeps the printed value; `binform validate` refuses it.)
# - xi(0) is not stated in the paper: we take 0.
name: paper_a_leader_only_realtime
description: >
  Five agents in R^2, xi' = -xi + u, y = xi; v* = [1, 1] known to agent 1 only; Prop. 2.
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
time: {dt: 0.002, duration: 15}
# binform run --mode realtime: every node on its own timer (docs/tutorials/realtime.md). The
# plant integrates at 500 Hz of simulated time and publishes odometry, velocity errors and
# /clock at 100 Hz; the sensor samples at 100 Hz, each agent updates at 100 Hz with the signs
# it holds; simulated time runs at half the wall clock (a wall-clock delay counts half).
realtime:
  plant_rate_hz: 500
  odom_rate_hz: 100
  sensor_rate_hz: 100
  control_rate_hz: 100
  real_time_factor: 0.5
