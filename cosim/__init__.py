"""The co-simulation: master, scenarios, metrics, reports and the ``cosim`` CLI."""

__version__ = "0.1.0"
