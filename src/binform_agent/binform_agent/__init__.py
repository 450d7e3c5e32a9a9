"""binform_agent: one agent's controllers (formation, velocity and disturbance internal models,
Sec. 5 observer) and the agent node that runs them."""
