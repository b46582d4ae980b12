"""The errors sgpgrid raises on bad input. The CLI turns each into a message and exit 2."""

from __future__ import annotations


class SgpgridError(Exception):
    """Base class of every error that is the user's input, not a bug."""


class ConfigError(SgpgridError, ValueError):
    """A malformed or invalid configuration (names the file, the key and what is wrong)."""


class InputError(SgpgridError, ValueError):
    """A malformed argument to the API: a wrong shape, NaN or inf, a value out of range."""


class MechanismError(InputError):
    """A degenerate mechanism: repeated legs, coincident or collinear anchors, bad limits."""


class StoreError(SgpgridError):
    """A workspace store that is missing, incomplete or inconsistent."""


class StoreLockedError(StoreError):
    """Another process is writing the store (the message names the process, host and time)."""


class StoreDamagedError(StoreError):
    """Chunks or records of a store are missing or corrupt (names the array and chunk)."""


class ConfigMismatchError(StoreError):
    """A store written by another configuration."""


class GridError(SgpgridError, ValueError):
    """A pose outside the grid, or an invalid grid."""


class StageMissingError(StoreError):
    """A store that lacks a stage another needs; the message names the command that adds it."""


class PlanningError(SgpgridError):
    """A planning query that cannot be answered as asked."""


class InvalidPoseError(PlanningError, GridError):
    """A start or goal outside the grid, outside the leg limits, or on a singularity."""


class DisconnectedError(PlanningError):
    """Start and goal in different aspects or components: no singularity-free path exists."""


class NoPathFoundError(PlanningError):
    """The budget ran out before start and goal were connected."""


class NoAssemblyModeError(PlanningError):
    """No other assembly mode of a pose's legs can be reached without a singularity."""
