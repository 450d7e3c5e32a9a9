"""The stall lines every lockstep node logs and the launcher reads back (ROS-free)."""

STALL_STARTED = "stall: no progress for "  # then "1 s, waiting for <what is missing>"
STALL_RESUMED = "stall: resumed after "  # then "<seconds> s"
STALL_NOT_RUNNING = "stall: this process did not run for "  # then "<seconds> s"
