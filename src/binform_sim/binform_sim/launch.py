"""The Python API of launch scripts (README "Launch scripts"; examples in launch/).

A :class:`LaunchDescription` holds a run: the scenario, the options, every node with its
parameters; change it (``override``, ``add_node``, ``external``) and :func:`launch` it.
``binform run`` is exactly ``launch(description_of(command line))``.
"""

from binform_sim.commands.launch import launch
from binform_sim.run.description import DescriptionError, LaunchDescription, NodeSpec
from binform_sim.run.plan import RunOptions

__all__ = ["DescriptionError", "LaunchDescription", "NodeSpec", "RunOptions", "launch"]
