"""binform_sensor: the simulated coarse relative-position sensor (binary signs per edge)."""
