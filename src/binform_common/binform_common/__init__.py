"""binform_common: what every binform node shares.

ROS-free core: linear-system discretization (:mod:`.discretize`), exosystems and internal
models (:mod:`.exosystem`), the agents' plant model (:mod:`.plant_model`), simulation-time
stamps (:mod:`.stamps`), parameter files (:mod:`.parameters`), topic names (:mod:`.topics`)
and the CDR codecs of the lockstep messages (:mod:`.wire`). The ROS side, in :mod:`.ros`:
the lockstep node base and message classes by type name."""
