"""The live view: a run's topics, a 3D scene of the formation and its error, served over
the Foxglove WebSocket protocol (``scene``, ``config``: ROS-free; ``node``: the server)."""
