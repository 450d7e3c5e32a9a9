"""The scenario room: a run described in one YAML file, read, checked and split per node.

Modules, bottom up: :mod:`.arrays` (numbers, vectors and matrices as files write them),
:mod:`.graph` (incidence, connectivity, cycles), :mod:`.model` (the :class:`Scenario` and
what each node may know of it), :mod:`.paper_results` (which result of the paper covers a
scenario), :mod:`.validation` (what those results need) and :mod:`.reading` (YAML in).
"""

from binform_sim.scenario.model import Problem, Scenario, ScenarioError
from binform_sim.scenario.reading import load_scenario, parse_scenario

__all__ = ["Problem", "Scenario", "ScenarioError", "load_scenario", "parse_scenario"]
