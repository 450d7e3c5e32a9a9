# Example parameters of the agent_2 node for the paper's run A, as `binform run
# config/paper/a_leader_only.yaml` writes them into DIR/params/agent_2.yaml. Start the node by hand:
#   python -m binform_agent.node --ros-args -r __node:=agent_2 --params-file src/binform_agent/config/agent_2.example.yaml
agent_2:
  ros__parameters:
    agent: 2
    dt: 0.001
    edges:
    - 1
    - 2
    - 3
    incidence:
    - 1.0
    - -1.0
    - -1.0
    variant: plain
    velocity:
      kind: internal_model
      phi:
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      phi_shape:
      - 2
      - 2
      gamma:
      - 1.0
      - 0.0
      - 0.0
      - 1.0
      gamma_shape:
      - 2
      - 2
      g:
      - 1.0
      - 0.0
      - 0.0
      - 1.0
      g_shape:
      - 2
      - 2
      initial:
      - 0.0
      - 0.0
      initial_shape:
      - 2
    steps: 30000
    timeout_s: 30.0
    startup_timeout_s: 60.0
    recorded: true
    use_sim_time: false
