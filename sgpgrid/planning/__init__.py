"""Singularity-free path planning on a labelled workspace (paper section 4).

Depends on :mod:`sgpgrid.workspace`, :mod:`sgpgrid.stages` (the stage registry) and
:mod:`sgpgrid.model`; never on analysis. The pieces stay separate, as in OMPL:
:class:`Validity` (state validity and motion validity), an objective
(:mod:`sgpgrid.planning.objective`), the planning space that joins them
(:class:`~sgpgrid.planning.space.PlanningSpace`) and :class:`Roadmap` with the anytime search,
which know nothing of the store; :class:`Planner` owns them for one component and
:func:`plan` is its one-call form. The OMPL adapter is :mod:`sgpgrid.planning.ompl`
(optional: ``pip install sgpgrid[ompl]``), and returns the same :class:`Plan`.
"""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "AssemblyMode": "sgpgrid.planning.assembly",
        "ClearanceObjective": "sgpgrid.planning.objective",
        "ComponentCells": "sgpgrid.planning.component",
        "LengthObjective": "sgpgrid.planning.objective",
        "MarginObjective": "sgpgrid.planning.objective",
        "Objective": "sgpgrid.planning.objective",
        "Plan": "sgpgrid.planning.result",
        "Planner": "sgpgrid.planning.planner",
        "PlanningSpace": "sgpgrid.planning.space",
        "Roadmap": "sgpgrid.planning.roadmap",
        "Validity": "sgpgrid.planning.validity",
        "assembly_modes": "sgpgrid.planning.assembly",
        "load_component": "sgpgrid.planning.component",
        "plan": "sgpgrid.planning.planner",
        "plan_assembly_change": "sgpgrid.planning.assembly",
        "smooth": "sgpgrid.planning.smoothing",
    },
)
