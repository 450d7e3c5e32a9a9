"""The commands that take a scenario through several rooms: validate, reference, run, and the
shared-memory clean-up of ``binform shm``. One module per command, each importing only what
that command needs (``binform validate`` loads no rosbags, rclpy or matplotlib)."""
