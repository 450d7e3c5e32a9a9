"""The ROS side of binform_common: the lockstep node base and message classes by name.

Everything else in binform_common is ROS-free (numpy and the standard library only)."""
