# Example parameters of the recorder node for the paper's run A, as `binform run
# config/paper/a_leader_only.yaml` writes them into DIR/params/recorder.yaml. Start the node by hand:
#   python -m binform_sim.bag.recorder --ros-args -r __node:=recorder --params-file src/binform_sim/config/recorder.example.yaml
recorder:
  ros__parameters:
    steps: 30000
    timeout_s: 30.0
    startup_timeout_s: 60.0
    recorded: true
    use_sim_time: false
    topics:
    - /binform/scenario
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
    - std_msgs/msg/String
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
