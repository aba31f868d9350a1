"""OpenEV-ThermoSciML: an open benchmark for integrated BEV thermal management."""

__version__ = "0.1.0"
