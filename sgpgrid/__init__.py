"""sgpgrid: workspace analysis and singularity-free path planning of Stewart-Gough platforms.

The public API: a mechanism (:class:`Mechanism`), its workspace on a grid (:class:`Grid`,
:func:`build_workspace` or the stages :func:`evaluate`, :func:`label`, :func:`clearance`,
then :class:`Workspace`), its volumes (paper Tables 1-3) and paths through it (:func:`plan`,
:class:`Planner`, :func:`plan_assembly_change`). Every name loads on first use, so
``import sgpgrid`` imports neither Numba nor Zarr nor any other heavy dependency, and
compiles nothing: kernels compile (or load from Numba's cache) on their first call.

Examples
--------
>>> import sgpgrid
>>> [part.isdigit() for part in sgpgrid.__version__.split(".")]
[True, True, True]
>>> mech = sgpgrid.Mechanism.paper()
>>> int(mech.state(sgpgrid.paper.P1))
1
"""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "__version__": "sgpgrid._version",
        # model
        "Mechanism": "sgpgrid.model.mechanism",
        # the workspace and the stages that fill it
        "Grid": "sgpgrid.workspace.grid",
        "Workspace": "sgpgrid.workspace.workspace",
        "open_workspace": "sgpgrid.workspace.workspace",
        "evaluate": "sgpgrid.stages.evaluate.stage",
        "label": "sgpgrid.stages.label.stage",
        "clearance": "sgpgrid.stages.clearance.stage",
        "build_workspace": "sgpgrid.stages.pipeline",
        "verify": "sgpgrid.stages.verify",
        # planning
        "plan": "sgpgrid.planning.planner",
        "Planner": "sgpgrid.planning.planner",
        "Plan": "sgpgrid.planning.result",
        "Validity": "sgpgrid.planning.validity",
        "assembly_modes": "sgpgrid.planning.assembly",
        "plan_assembly_change": "sgpgrid.planning.assembly",
        # analysis
        "volume_fixed_orientation": "sgpgrid.analysis.tables",
        "volume_bounded_orientation": "sgpgrid.analysis.tables",
        "adaptive_volume": "sgpgrid.analysis.adaptive",
        "position_masks": "sgpgrid.analysis.projection",
        "grid_summary": "sgpgrid.analysis.summary",
        # configurations
        "Config": "sgpgrid.app.config",
        "load_config": "sgpgrid.app.config",
        "run_config": "sgpgrid.app.runner",
        # design sweeps
        "sweep": "sgpgrid.app.sweep.api",
        "SweepDataset": "sgpgrid.app.sweep.dataset",
        # errors (every one is in sgpgrid.errors) and the paper's constants
        "SgpgridError": "sgpgrid.errors",
        "errors": "sgpgrid.errors",
        "paper": "sgpgrid.paper",
    },
)
