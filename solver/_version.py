"""The package version (its own module, so that solver's modules import it without importing solver)."""

__version__ = "0.1.0"
