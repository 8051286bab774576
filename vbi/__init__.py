"""vbi: vehicle-bridge interaction and output-only modal identification from parked cars.

A reproducible study of Ercolessi, Fabbrocino & Rainieri, *Indirect Measurements of
Bridge Vibrations as an Experimental Tool Supporting Periodic Inspections*,
Infrastructures 2021, 6(3), 39.
"""
__version__ = "0.1.0"

from .errors import VbiError, ParameterError, InputFileError  # noqa: E402,F401

__all__ = ["__version__", "VbiError", "ParameterError", "InputFileError"]
