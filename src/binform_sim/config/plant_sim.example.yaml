# Example parameters of the plant_sim node for the paper's run A, as `binform run
# config/paper/a_leader_only.yaml` writes them into DIR/params/plant_sim.yaml. Start the node by hand:
#   python -m binform_sim.plant.node --ros-args -r __node:=plant_sim --params-file src/binform_sim/config/plant_sim.example.yaml
plant_sim:
  ros__parameters:
    dt: 0.001
    steps: 30000
    agents: 5
    x0:
    - 0.5
    - -0.5
    - 0.5
    - 1.0
    - 1.0
    - 0.5
    - 0.8
    - 0.0
    - 1.1
    - 0.0
    x0_shape:
    - 5
    - 2
    xi0:
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    xi0_shape:
    - 5
    - 2
    agent_1:
      family: linear
      a: 1.0
      b: 1.0
      c: 0.0
    agent_2:
      family: linear
      a: 1.0
      b: 1.0
      c: 0.0
    agent_3:
      family: linear
      a: 1.0
      b: 1.0
      c: 0.0
    agent_4:
      family: linear
      a: 1.0
      b: 1.0
      c: 0.0
    agent_5:
      family: linear
      a: 1.0
      b: 1.0
      c: 0.0
    timeout_s: 30.0
    startup_timeout_s: 60.0
    recorded: true
    use_sim_time: false
    peers:
    - agent_1
    - agent_2
    - agent_3
    - agent_4
    - agent_5
    - coarse_sensor
    - recorder
    max_lead: 200
    pace: 0.0
