"""rps3: kinematics and dynamics of 3-RPS parallel robots with load-dependent friction in every
joint (Python bindings of the Rust library). See ``rps3/_rps3.pyi`` for every function with its
units, and ``python/README.md`` for a tutorial.

Three lines to drive forces with friction::

    import rps3
    robot = rps3.Robot.preset("zhang2018-regular")
    r = robot.inverse([0.0, 0.5, 1.1345], [0.0, 0.1, 0.0], [0.0, 0.0, 0.0])   # r.tau in N
"""

from ._rps3 import (
    ConfigError,
    Error,
    IdentificationError,
    Inverse,
    JammingError,
    Robot,
    SingularError,
    UnreachableError,
    __version__,
    presets,
)

__all__ = [
    "ConfigError",
    "Error",
    "IdentificationError",
    "Inverse",
    "JammingError",
    "Robot",
    "SingularError",
    "UnreachableError",
    "__version__",
    "presets",
]
