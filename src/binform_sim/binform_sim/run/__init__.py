"""The run room: the centralized reference run (:mod:`.reference`) and the distributed run,
from its plan (:mod:`.plan`: nodes, modules, parameters) through its domain (:mod:`.domains`),
environment and DDS profile (:mod:`.environment`, :mod:`.dds_profile`) to the process
supervision (:mod:`.launcher`), shared-memory clean-up (:mod:`.shm`) and progress display."""
