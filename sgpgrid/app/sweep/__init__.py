"""Design sweeps: one workspace analysis per design of a parameter sweep, as a dataset.

docs/sweeps.md. Public names are exported from :mod:`sgpgrid`.
"""
