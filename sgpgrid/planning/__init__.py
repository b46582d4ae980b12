"""Singularity-free path planning on a labelled workspace (paper section 4).

Depends on :mod:`sgpgrid.workspace` and :mod:`sgpgrid.model`; never on analysis. The pieces
stay separate, as in OMPL: :class:`Validity` (state validity, motion validity, cost) and
:class:`Roadmap` (the PRM*, which knows nothing of the store), composed by :func:`plan`.
The OMPL adapter is :mod:`sgpgrid.planning.ompl` (optional: ``pip install sgpgrid[ompl]``).
"""

from sgpgrid.planning.assembly import AssemblyMode, assembly_modes, plan_assembly_change
from sgpgrid.planning.component import ComponentCells, load_component
from sgpgrid.planning.planner import clear_roadmaps, plan
from sgpgrid.planning.result import Plan
from sgpgrid.planning.roadmap import Roadmap
from sgpgrid.planning.smoothing import smooth
from sgpgrid.planning.validity import Validity

__all__ = [
    "AssemblyMode",
    "ComponentCells",
    "Plan",
    "Roadmap",
    "Validity",
    "assembly_modes",
    "clear_roadmaps",
    "load_component",
    "plan",
    "plan_assembly_change",
    "smooth",
]
