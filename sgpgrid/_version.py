"""The package version, in the base layer so that the store can record it."""

__version__ = "1.2.0"
