"""Type stubs of the native module ``rps3._rps3`` (re-exported by ``rps3``).

Conventions (every function):

- SI units: m, rad, s, N, N·m, kg.
- Task coordinates X in the canonical order x, y, z, roll, pitch (θ), yaw restricted to the
  robot's three chosen ones; for the built-in robots (the paper's family) X = (x, z, θ):
  O2's x and z in the fixed frame (m) and θ, the angle of the platform's outer normal from the
  fixed x axis (rad; π/2 = platform parallel to the base). ``Robot.coordinates`` lists them.
  Xd = dX/dt (m/s, rad/s), Xdd = d²X/dt² (m/s², rad/s²).
- Arrays are float64 numpy arrays: one state has shape (3,), a batch (N, 3) (C order is
  fastest; any strides are read correctly). Python sequences of numbers are accepted too.
  Another dtype raises TypeError, another shape ValueError; nothing crashes.
- Drive forces τ_n are the prismatic actuator forces along leg n, N (τ > 0 pushes the rod out).
"""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]

class Error(ValueError):
    """Base class of every rps3 error; the message is the command-line tool's message
    (naming the file, key, sample, leg, joint and the measure)."""

class ConfigError(Error):
    """Invalid config (file, TOML text, or unknown preset): names the file, the dotted key and
    the reason (the CLI exits 3)."""

class SingularError(Error):
    """Singular configuration: type-II (parallel) singularity (in-plane block condition κ₁ >
    1e8), constraint singularity (out-of-plane block), or a leg along its revolute axis. The
    message states the measure (the CLI exits 4). ``status`` tag: ``singular``."""

class UnreachableError(Error):
    """Unreachable pose or drive input: a leg at zero length (type I, length ρ in m) or a drive
    input q (m) outside the stroke, or no assembly mode for q (the CLI exits 4). ``status``
    tags: ``leg_length``, ``stroke``."""

class JammingError(Error):
    """The coupled friction problem has no fixed point (jamming: the branch continued from
    μ = 0 folds at μ/μ_c < 1; the message names the joint and the loop gain) or none was found
    (the CLI exits 4). ``status`` tags: ``no_fixed_point``, ``not_found``."""

class IdentificationError(Error):
    """Measurements that cannot support the requested identification (``Robot.identify``; the
    CLI's ``identify`` exits 4): the legs do not move (range of q ≤ 1e-6 m), a leg's velocity
    q̇ never reverses (its Coulomb friction cannot be told from a constant force), or no
    Coulomb coefficient is identifiable ("not exciting"). An invalid measurement file or array
    (a missing column, a non-finite value, t not strictly increasing or not uniform, too few
    samples) is a ConfigError instead (the CLI exits 3)."""

def presets() -> List[Tuple[str, str]]:
    """The built-in robots as (name, one-line description) pairs (as ``rps3 presets``)."""

class Inverse:
    """Result of ``Robot.inverse``. For one state the arrays have shapes (3,), (3,), (9,) and
    ``status`` is a str; for a batch of N they are (N, 3), (N, 3), (N, 9) and ``status`` is a
    list of N str. A failed sample has NaN in ``tau`` and ``normals`` (and in ``tau_ideal``
    unless only the friction problem failed: then ``tau_ideal`` holds the frictionless forces,
    as ``timeseries.csv`` does)."""

    tau_ideal: npt.NDArray[np.float64]
    """Frictionless drive forces τ_ideal, N, (3,) or (N, 3) (paper eq. 21)."""
    tau: npt.NDArray[np.float64]
    """Drive forces with friction in all nine joints under the chosen coupling, N, (3,) or
    (N, 3) (paper eq. 28). Equals ``tau_ideal`` with ``coupling="none"``."""
    normals: npt.NDArray[np.float64]
    """Joint normal forces used by the friction law, N, (9,) or (N, 9), ordered N_P1..3
    (prismatic: lateral force on the rod), N_R1..3 (revolute: radial force on the pin),
    N_S1..3 (spherical: ball force magnitude). Zeros with ``coupling="none"``."""
    status: Union[str, List[str]]
    """Per sample, spelled as the ``status`` column of ``timeseries.csv``: ``ok``,
    ``leg_length``, ``stroke``, ``singular``, ``no_fixed_point``, ``not_found``, plus
    ``non_finite`` (a NaN or infinite input, or a non-finite result)."""
    ok: Union[bool, npt.NDArray[np.bool_]]
    """True where ``status == "ok"``; bool or (N,) bool array."""
    iterations: Union[int, npt.NDArray[np.uint32]]
    """Friction fixed-point steps per sample (0 for one-pass, frictionless or failed)."""
    failures: Dict[int, str]
    """Sample index → the CLI's message for every failed sample (index 0 for one state);
    empty when all succeeded."""

class Robot:
    """A 3-RPS robot (geometry, bodies, friction, load, optional trajectory), immutable.
    Real-time solvers are built on first use and cached; one Robot may be used from many
    threads."""

    @staticmethod
    def preset(name: str) -> "Robot":
        """A built-in robot by name (``rps3.presets()``); unknown name: ConfigError."""
    @staticmethod
    def from_toml(path: Union[str, "os.PathLike[str]"]) -> "Robot":
        """A robot from a TOML config file (keys and units as ``rps3 preset NAME`` prints;
        ``trajectory.file`` relative to the file's directory). Invalid: ConfigError naming the
        file, key and reason."""
    @staticmethod
    def from_toml_str(text: str, name: str = "<string>", base_dir: Optional[str] = None) -> "Robot":
        """A robot from TOML text. ``name`` labels error messages; ``base_dir`` (default the
        current directory) resolves a relative ``trajectory.file``. Invalid: ConfigError."""
    def to_toml(self) -> str:
        """The config as TOML text (SI units); ``Robot.from_toml_str`` reads it back to the same
        robot, bit for bit."""
    @property
    def name(self) -> str:
        """The robot's name (free text from the config)."""
    @property
    def coordinates(self) -> List[Tuple[str, str]]:
        """The task coordinates of X in order with their units: those of the config's
        [trajectory] (without one: x, z, theta for the paper's family, else z, roll, pitch),
        e.g. [("x", "m"), ("z", "m"), ("theta", "rad")]."""
    @property
    def coupling(self) -> str:
        """The config's friction coupling: "coupled" (fixed point of normals and friction) or
        "one-pass" (the paper's procedure)."""
    def inverse(
        self,
        X: ArrayLike,
        Xd: Optional[ArrayLike] = None,
        Xdd: Optional[ArrayLike] = None,
        coupling: Optional[str] = None,
        raise_on_error: bool = False,
        threads: Optional[int] = None,
        load: Optional[ArrayLike] = None,
    ) -> Inverse:
        """Inverse dynamics (X, Ẋ, Ẍ) ⇒ τ_ideal, τ, normals by the real-time structured solver
        (docs/model.md §6, §7), with "Coulomb + viscous" friction in all nine joints.

        X: task coordinates, (3,) or (N, 3), m and rad. Xd: rates, m/s and rad/s. Xdd:
        accelerations, m/s² and rad/s². Xd and Xdd default to zeros (at rest) and must have
        X's shape. coupling: None (the config's), "coupled", "one-pass" or "none" (no friction:
        τ = τ_ideal). A batch runs with the GIL released on all cores (the rayon pool), or on
        ``threads`` worker threads when given (a pool built for the call, ≈ 0.1 ms).
        load: the external wrench on the platform in place of the config's, applied at O2 in
        fixed-frame components, (F_x, F_y, F_z, M_x, M_y, M_z) in N and N·m: (6,) for every
        sample, or (N, 6) per sample of a batch.

        Failed samples (singular, unreachable, jamming, non-finite) are marked: NaN values,
        their ``status`` tag and ``failures[i]`` message. With ``raise_on_error=True`` the first
        failed sample raises instead: SingularError, UnreachableError, JammingError, or Error
        for a non-finite input (the message starts "sample i: " for a batch)."""
    def fk(self, q: ArrayLike, guess: Optional[ArrayLike] = None) -> npt.NDArray[np.float64]:
        """Forward kinematics q ⇒ X. q: drive inputs (3,), m (q_n = ρ_n − L_n, the leg length
        minus its zero length). Without ``guess``: every real assembly mode as an (M, 3) array
        of X (m, m, rad; θ in (−π, π]), sorted by θ; M = 0 when q is unreachable or outside the
        stroke. With ``guess`` (3,): the mode nearest to it, (3,), on the guess's θ branch;
        unreachable: UnreachableError."""
    def fk_all(self, q: ArrayLike) -> List[Dict[str, Any]]:
        """Forward kinematics for any geometry (the CLI's ``rps3 fk``): every real assembly mode
        for drive inputs q (3,) m, sorted by (z, x, y) of O2. Each is a dict: ``pose`` (6,)
        (x, y, z in m, roll, pitch, yaw in rad, R = R_z(yaw)·R_y(pitch)·R_x(roll); θ = π/2 −
        pitch), ``rotation`` (3, 3) platform → fixed frame, ``leg_angles`` (3,) rad,
        ``joints`` (3, 3) ball centres S_n in m (row n), ``residual`` (m, the largest violation
        of the closure at that pose), ``label`` (str: side of the base plane, upright or
        inverted, per-leg branch, Jacobian sign). Empty when there is no real assembly; q not
        finite or unreachable: UnreachableError."""
    def check(
        self, X: ArrayLike, Xd: Optional[ArrayLike] = None, Xdd: Optional[ArrayLike] = None
    ) -> Dict[str, Any]:
        """Singularity diagnostics of one state (the CLI's ``check --pose``; X (3,) in m, m,
        rad; Xd, Xdd default to zeros). Returns a dict: ``singular`` (bool), ``margin``
        (dimensionless distance from singularity, −1 for type I), ``summary`` and ``report``
        (the CLI's text), ``characteristic_length`` (L_c, m), ``type_i`` (bool), ``legs``
        (``rho`` (3,) leg lengths m, ``q`` (3,) drive inputs m, ``degenerate``,
        ``out_of_stroke``), ``type_ii`` (None when a leg is degenerate, else ``singular``,
        ``cond`` of the non-dimensional J̃_q, ``det``, ``singular_values`` (3,), ``null_motion``
        (3,) the unseen Ẋ (m/s, rad/s), ``unbalanced`` (N·m: moment of the required wrench
        about the concurrency point), ``concurrency_point`` (2,) (x, z) m or None),
        ``constraint`` (None or ``singular``, ``rank``, ``ratio`` σ_min/σ_max,
        ``singular_values`` N), ``uncontrolled`` (bool: motion with actuators locked),
        ``reaction_rank`` (rank of the 42 × 42 reaction system, 42 when regular)."""
    def trajectory(self) -> Dict[str, npt.NDArray[np.float64]]:
        """The config's trajectory, sampled as ``simulate`` samples it: ``t`` (N,) s, ``X``
        (N, 3) m and rad, ``Xd`` (N, 3) m/s and rad/s, ``Xdd`` (N, 3) m/s² and rad/s². No
        [trajectory]: ConfigError."""
    def simulate(self) -> Dict[str, Any]:
        """The CLI's ``simulate`` in memory (dense reference solve, Lagrange cross-check and
        energy audit per sample, on all cores with the GIL released). Returns every
        ``timeseries.csv`` column by its CSV name (float64 (N,) arrays in the CSV's units —
        t s; x, z m; theta rad; q m; tau N; N_* N; friction torques N·m, forces N; powers W —
        with NaN for empty cells; text columns such as ``status`` as lists of str), plus
        ``summary``: the dict of ``summary.json``. No [trajectory]: ConfigError."""
    def forward(self, raise_on_error: bool = False) -> Dict[str, Any]:
        """The CLI's ``forward`` in memory (docs/model.md §11): integrate the robot under the
        config's ``[forward]`` drive forces (the inverse model along ``[trajectory]``, constant,
        or a CSV file) with load-dependent stick–slip friction, the GIL released. Returns every
        column of ``rps3 forward``'s ``timeseries.csv`` by its CSV name — simulate's columns
        (t s; x, z m; theta rad; q m, qd m/s, qdd m/s²; ``tau_1..3`` the applied drive forces N;
        ``tau_ideal_*`` the frictionless forces of the computed motion N; N_* N; friction
        torques N·m and forces N; reactions N and N·m; powers W), then ``stuck_P1..S3`` (1.0
        while a joint is held at zero sliding speed), ``energy`` T + V (J), ``work`` (J),
        ``energy_balance`` (J) and ``tau_residual`` (N) — as float64 (N,) arrays parsed from
        the CSV text (bit for bit the CLI's numbers; NaN for empty cells; text columns as lists
        of str), plus ``summary``: the dict of its ``summary.json`` (stick/slip events, energy
        drift, steps, ``failure``; ``wall_time_s`` is this call's).

        No ``[forward]`` (or a drive or start the config cannot supply): ConfigError. A run that
        stops early (stroke, workspace, singularity, jamming) returns the rows computed with
        ``summary["failure"]`` set; with ``raise_on_error=True`` it raises instead, with the
        CLI's message: JammingError for friction jamming (no consistent stick/slip mode, or no
        friction solution of the inverse drive), UnreachableError for a leg leaving its stroke
        or reaching zero length, SingularError for a singular pose, Error otherwise."""
    def control(self, compare: bool = False, raise_on_error: bool = False) -> Dict[str, Any]:
        """The CLI's ``control`` in memory (docs/model.md §12): the discrete PD + feedforward
        controller at ``[control] rate`` (defaults without the table) on the simulated plant
        (the config with its ``[plant]`` overrides) tracking the harmonic ``[trajectory]``, the
        GIL released. Returns every column of ``rps3 control``'s ``timeseries.csv`` for the
        configured law, one row per controller period — t s; the plant's x, z m and theta rad;
        q m, qd m/s; q_ref, qd_ref; q_meas (encoder) m, qd_est m/s; e = q_ref − q m; tau_ff,
        tau_cmd, tau N; friction torques N·m and forces N; stuck flags; position_error m,
        orientation_error rad; the platform's full state — as float64 (N,) arrays (bit for bit
        the CLI's numbers), plus ``summary``: the dict of its ``summary.json`` (RMS and maximum
        tracking errors, the controller's cost per period in ns, wall time: this call's). With
        ``compare=True`` every feedforward law is run and ``laws`` maps each law's name to its
        columns (the summary compares them, as ``--compare``).

        No harmonic ``[trajectory]`` or unstable gains: ConfigError (the CLI exits 3). A run
        that fails part-way (stroke, singularity, jamming, a diverging loop) returns the rows
        computed with the failure in ``summary``; with ``raise_on_error=True`` it raises
        instead with the CLI's message (naming the law, the time and the cause): JammingError
        for friction jamming, UnreachableError for a leg outside its stroke or at zero length,
        SingularError for a singular pose, Error otherwise (e.g. a diverging loop)."""
    def identify(
        self,
        t: Union[ArrayLike, str, "os.PathLike[str]"],
        q: Optional[ArrayLike] = None,
        tau: Optional[ArrayLike] = None,
        *,
        params: str = "friction",
        window: float = 0.16,
        order: int = 5,
        reversal_fraction: float = 0.02,
        guess: Optional[ArrayLike] = None,
    ) -> Dict[str, Any]:
        """The CLI's ``identify`` in memory (docs/model.md §13): the Coulomb coefficient μ_c
        (dimensionless) and the viscous coefficient f_v (N·s/m) of each joint class
        (prismatic, revolute, spherical), and with ``params="friction+payload"`` also the
        platform mass (kg) and COM (m, platform frame), estimated from measured leg
        displacements and drive forces, with this robot as the nominal model (its coupling is
        the model fitted). The GIL is released.

        Measurements: ``t`` (N,) sample times in s (strictly increasing, uniform to 1e-3 of the
        step), ``q`` (N, 3) leg displacements from the zero lengths in m (q_n = ρ_n − L_n),
        ``tau`` (N, 3) measured drive forces in N (τ > 0 pushes the rod out); or ``t`` is the
        path of a measurement CSV (header ``t,q1,q2,q3,tau_1,tau_2,tau_3``, a ``simulate``
        ``timeseries.csv`` is accepted) and ``q``, ``tau`` are omitted. ``window``: the
        Savitzky–Golay window 2mΔt in s (m samples dropped at each end); ``order``: its
        polynomial degree; ``reversal_fraction``: a sample is dropped when a joint's sliding
        speed (m/s at the sliding surface) is below this fraction of its RMS speed.
        ``guess``: (3,) a pose in the task coordinates (m, rad) whose nearest assembly mode the
        forward kinematics takes at the first sample (default the config's ``[identify]
        guess``, else its ``[trajectory]`` pose at t = 0).

        Returns a dict with every key of ``identification.json``: ``parameters`` (a list of
        dicts: ``name`` e.g. ``friction.revolute.viscous``, ``estimate``, ``std``,
        ``std_correlated`` (the std for serially correlated residuals), ``rel_std_percent``,
        ``nominal``, ``identifiable``, ``unit``, ``plausible_magnitude``, ``one_pass_start``;
        values in the parameter's unit), ``residual_rms`` (3,) N per leg,
        ``residual_autocorrelation`` (3,) lag-1 ρ per leg, ``std_inflation``, ``sigma`` N,
        ``cond``, ``samples_used``, ``samples_total``, ``dropped_edges``,
        ``dropped_reversal``, ``method``, ``warnings`` (list of str), ``coupling``,
        ``identifiable_rule``, ``filter``, ``reversal``, ``optimizer`` — the numbers equal the
        CLI's for the same data — plus ``identified_toml`` (the text of ``identified.toml``: the
        config with the estimates in ``[friction.<class>]`` tables), ``robot`` (the identified
        model as a Robot), ``table`` (the CLI's stdout table), ``t_used`` (M,) s the samples
        fitted, ``X``, ``Xd``, ``Xdd`` (M, 3) their states (m, rad and rates), ``tau_measured``
        and ``tau_model`` (M, 3) N.

        Invalid measurements (a missing column, a non-finite value, t not strictly increasing
        or not uniform, too few samples): ConfigError naming the file (or the arrays), the
        column and the row (1-based sample). Data that cannot support the request (legs that do
        not move, a velocity that never reverses, not exciting): IdentificationError; a sample
        the model cannot reach or solve: UnreachableError, SingularError or JammingError. The
        messages are the CLI's. Wrong shapes: ValueError; another dtype than float64:
        TypeError; ``params`` other than "friction" or "friction+payload": ValueError."""
