"""binform_sim: the plant simulator and the run harness (scenarios, reference run, CLI)."""
