# Example parameters of the coarse_sensor node for the paper's run A, as `binform run
# config/paper/a_leader_only.yaml` writes them into DIR/params/coarse_sensor.yaml. Start the node by hand:
#   python -m binform_sensor.node --ros-args -r __node:=coarse_sensor --params-file src/binform_sensor/config/coarse_sensor.example.yaml
coarse_sensor:
  ros__parameters:
    agents: 5
    dt: 0.001
    heads:
    - 2
    - 3
    - 4
    - 4
    - 5
    - 5
    tails:
    - 1
    - 2
    - 2
    - 3
    - 3
    - 4
    z_star:
    - 0.0
    - 2.0
    - 1.0
    - 1.7320508075688772
    - 2.0
    - 0.0
    - 1.0
    - -1.7320508075688772
    - 1.0
    - -3.732050807568877
    - 0.0
    - -2.0
    z_star_shape:
    - 6
    - 2
    steps: 30000
    timeout_s: 30.0
    startup_timeout_s: 60.0
    recorded: true
    use_sim_time: false
