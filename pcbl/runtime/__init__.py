"""The runtime: compiled machines run slice by slice on a robot.

:mod:`~pcbl.runtime.scheduler` is the cooperative, deterministic slice loop (sensors
in, every instance once, motor commands out); :mod:`~pcbl.runtime.channels` routes
messages with fixed priorities: suppression, inhibition and ``combine`` merging;
:mod:`~pcbl.runtime.trace` records slices for traces; :mod:`~pcbl.runtime.arbiter`
runs a learner block's partial-rule decision at run time.

May use: :mod:`pcbl.compile` (the compiled program), :mod:`pcbl.learning`,
:mod:`pcbl.lang`'s data (the LinkedProgram, the AST) and :mod:`pcbl.core`; never the
checker or the parser.
"""

def __getattr__(name: str):
    # ``pcbl.runtime.Runtime`` without importing the scheduler (and numpy) for every
    # use of the package's lighter modules (traces).
    if name == "Runtime":
        from pcbl.runtime.scheduler import Runtime

        return Runtime
    raise AttributeError(f"module 'pcbl.runtime' has no attribute {name!r}")
