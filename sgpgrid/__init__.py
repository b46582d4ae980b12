"""sgpgrid: workspace analysis and singularity-free path planning of Stewart-Gough platforms."""

__version__ = "0.1.0"
