"""Singularity-free path planning on a labelled workspace (paper section 4).

Depends on :mod:`sgpgrid.workspace` and :mod:`sgpgrid.model`; never on analysis.
"""

__all__: list[str] = []
