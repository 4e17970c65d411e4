"""The package version, one place for the package and the command line."""

__version__ = "0.3.0.dev0"
