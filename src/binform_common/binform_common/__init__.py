"""binform_common: what every binform node shares, and nothing more: topic names, QoS,
simulation-time stamps, wire codecs and the lockstep node helpers."""
