# Example parameters of the recorder node for the paper's run A, as `binform run
# config/paper/a_leader_only.yaml` writes them into DIR/params/recorder.yaml. Start the node by hand:
#   python -m binform_sim.bag.recorder --ros-args -r __node:=recorder --params-file src/binform_sim/config/recorder.example.yaml
recorder:
  ros__parameters:
    steps: 30000
    dt: 0.001
    timeout_s: 30.0
    startup_timeout_s: 60.0
    recorded: true
    use_sim_time: false
    topics:
    - /clock
    - /agent_1/odom
    - /agent_1/velocity_error
    - /agent_1/cmd_vel
    - /agent_1/force
    - /agent_2/odom
    - /agent_2/velocity_error
    - /agent_2/cmd_vel
    - /agent_2/force
    - /agent_2/controller_state
    - /agent_3/odom
    - /agent_3/velocity_error
    - /agent_3/cmd_vel
    - /agent_3/force
    - /agent_3/controller_state
    - /agent_4/odom
    - /agent_4/velocity_error
    - /agent_4/cmd_vel
    - /agent_4/force
    - /agent_4/controller_state
    - /agent_5/odom
    - /agent_5/velocity_error
    - /agent_5/cmd_vel
    - /agent_5/force
    - /agent_5/controller_state
    - /edge_1/sign
    - /edge_2/sign
    - /edge_3/sign
    - /edge_4/sign
    - /edge_5/sign
    - /edge_6/sign
    types:
    - rosgraph_msgs/msg/Clock
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/TwistStamped
    - geometry_msgs/msg/WrenchStamped
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/TwistStamped
    - geometry_msgs/msg/WrenchStamped
    - std_msgs/msg/Float64MultiArray
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/TwistStamped
    - geometry_msgs/msg/WrenchStamped
    - std_msgs/msg/Float64MultiArray
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/TwistStamped
    - geometry_msgs/msg/WrenchStamped
    - std_msgs/msg/Float64MultiArray
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/TwistStamped
    - geometry_msgs/msg/WrenchStamped
    - std_msgs/msg/Float64MultiArray
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/Vector3Stamped
    - geometry_msgs/msg/Vector3Stamped
    bag: runs/a_leader_only/bag
    scenario_yaml: "# Paper run A (Sec. 6, Figs. 1-3): constant reference velocity\
      \ v* = [1 1] known only to the\n# leader (agent 1); followers recover it with\
      \ the internal model of Prop. 2.\n#\n# Corrected from the printed text:\n# -\
      \ z4* is printed as [1, sqrt3]. With it z* is not in range(B^T): the cycles\
      \ 2-3-4 and 3-4-5\n#   do not close (each misses by [0, 2 sqrt3]), so no formation\
      \ satisfies it. We use\n#   z4* = [1, -sqrt3], the only value that closes both\
      \ cycles; the shape is then\n#   x1 = (0,0), x2 = (0,2), x3 = (1, 2+sqrt3),\
      \ x4 = (2,2), x5 = (2,0), every edge of length 2.\n#   (printed_z_star.yaml\
      \ keeps the printed value; `binform validate` refuses it.)\n# - xi(0) is not\
      \ stated in the paper: we take 0.\nname: paper_a_leader_only\ndescription: >\n\
      \  Five agents in R^2, xi' = -xi + u, y = xi; v* = [1, 1] known to agent 1 only;\
      \ Prop. 2.\ndimension: 2\nagents: 5\ngraph:\n  # [head, tail]: z_k = x_head\
      \ - x_tail (the +1 entry of column k of the paper's B is the head)\n  edges:\
      \ [[2, 1], [3, 2], [4, 2], [4, 3], [5, 3], [5, 4]]\nformation:\n  z_star: [[0,\
      \ 2], [1, \"sqrt(3)\"], [2, 0], [1, \"-sqrt(3)\"], [1, \"-2 - sqrt(3)\"], [0,\
      \ -2]]\ninitial:\n  x: [[0.5, -0.5], [0.5, 1], [1, 0.5], [0.8, 0], [1.1, 0]]\n\
      \  xi: 0\nplant: {model: linear, a: 1, b: 1}            # f(xi) = -xi, g = I_2,\
      \ h(xi) = xi\nreference_velocity:\n  known_to: leader\n  leader: 1\n  Phi: {zeros:\
      \ [2, 2]}\n  Gamma: {eye: 2}\n  G: {eye: 2}\n  w0: [1, 1]\n  eta0: 0       \
      \                               # eta_i(0) = 0, i = 2..5\ncontroller: {variant:\
      \ plain}\ntime: {dt: 0.001, duration: 30}\n"
    compression: zstd
