"""The co-simulation: master, scenarios, metrics, reports, studies, the Python API and the ``cosim`` CLI.

The Python API is re-exported here, loaded on first use (``import cosim.scenario`` stays light):

>>> import cosim
>>> run = cosim.run("scenarios/lti_switched_12bit.yaml", set={"duration": 0.5})  # doctest: +SKIP
>>> run.passed  # doctest: +SKIP

Layers. Imports run one way, from the top down; no module imports one above it, lazily or not
(a test holds this):

1. ``cli``, ``commands`` (and ``commands_identify``, ``commands_cache``): the command line: arguments in,
   exit codes out; ``python -m cosim`` (``__main__``) over it.
2. ``api``: the Python API; every sub-command is a thin layer over it.
3. ``studies`` (sweeps, tuning, their executors and reports), ``bench``, ``export`` (the controller
   FMU) and ``commissioning`` (identification: experiments on the plant, the fit, its report).
4. ``runner`` (a scenario made into a run), ``controllers``, ``precompute``.
5. ``results``: tables, summary, reports, figures, comparison, the results lock. They read
   recordings, so they sit above the master.
6. ``fmu.isolation``: the master's supervised twin (the loop in a forked, watched process). It is
   handed what it needs (how to instantiate the plant, the loop's options) by the runner.
7. ``master``: the co-simulation loop.
8. ``fmu`` (plant, controller FMU, preflight, units, supervise) and ``sensors``.
9. ``scenario_files`` (overrides, overlays, loading) over ``scenario`` (the model; its ``identify:``
   section in ``scenario_identify``) over ``validation`` (the words of every bad-input error), and
   ``versions``, ``errors``, ``budget`` (the resource budget every command checks before work) and ``cache``
   (the on-disk cache's parts), ``progress`` (bars on a terminal or in a notebook).

Below ``cosim`` lie ``controller`` (the real-time controller: its C library, its Python binding, and the FMI
glue of its exported FMU) and ``fmu_plant``.
"""

__version__ = "0.1.0"

API_NAMES = (
    "Run",
    "Scenario",
    "SweepResult",
    "TuneResult",
    "CycleResult",
    "load_scenario",
    "run",
    "load_run",
    "compare",
    "default_out",
    "sweep",
    "tune",
    "cycle",
    "check_fmu",
    "export_controller",
    "identify",
    "validate",
    "schema",
    "controller_from_scenario",
    "report",
    "bench",
    "build_fmu",
)
_ERRORS = ("CosimError", "InputError", "RunAborted")

__all__ = [*API_NAMES, *_ERRORS]


def __getattr__(name: str):
    if name in API_NAMES:
        from . import api

        return getattr(api, name)
    if name in _ERRORS:
        from . import errors

        return getattr(errors, name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*__all__, "__version__"])  # the API, not this module's machinery
