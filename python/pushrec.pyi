"""pushrec: generated quadruped dynamics kernels, the push-recovery controller
and its simulator, for the robot the extension was built for (PUSHREC_ROBOT).

Arrays are float64 NumPy arrays, C-contiguous, SI units, world frame; q is
(x, y, z, roll, pitch, yaw, 12 joints), legs in the order LF, LH, RH, RF.
Bad input raises TypeError (not a float64 array, or a scenario value that is
not TOML data) or ValueError (wrong shape, non-contiguous, NaN or ±inf, a bad
scenario, law or backend), with the messages of the `pushrec` command line.
"""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
#: The keys of `kernels` and `kernels_batch` (those of `pushrec kernels`).
KERNEL_KEYS: List[str]

FloatArray = npt.NDArray[np.float64]
ScenarioSource = Union[str, "os.PathLike[str]", Mapping[str, Any]]
#: The feet on the ground: 4 bools in leg order (LF, LH, RH, RF; a sequence or a
#: bool array), or the written set, the legs' numbers in cycle order ("1234", "123", "24").
#: At least two feet; ValueError otherwise.
Stance = Union[Sequence[bool], npt.NDArray[np.bool_], str]

def robot() -> Dict[str, Any]:
    """The built robot: name, coordinates (18 names), legs (name, joints, foot),
    masses (body → kg), total_mass, torque_limits (12, N·m; NaN: none),
    joint_ranges (12×2, rad), stance (12, rad), robot_toml, urdf."""

def kernels(
    q: FloatArray,
    qd: FloatArray,
    normals: Optional[FloatArray] = None,
    out: Optional[Dict[str, FloatArray]] = None,
    stance: Optional[Stance] = None,
) -> Dict[str, FloatArray]:
    """The kernels at one state, q and qd of shape (18,) (read in place): M
    (18×18), V (18), G (18), J (12×18), Jdot_qd (12), feet (12), S (18×6) and
    c (18) (qdd = S β̈ + c), L1 (4×6), L2 (4). normals (12,): the unit ground
    normal under each foot (world, leg order), which places ball feet's
    contact points; world z when omitted. stance: S, c, L1, L2 are then that
    stance set's, (18, dim β), (18,), (m, dim β), (m,) with dim β = 6 + 3 per
    swing leg and m support edges in the conventions' order (123: 31, 23, 12;
    a diagonal 13: 31, 13); all four feet give the arrays of no stance, bit for
    bit. out: a dict holding every key with a writeable C-contiguous float64
    array of that shape (the stance set's shapes with stance; c may be left
    out), written into and returned (no array is created); ValueError if one
    is missing, of the wrong shape (the message gives the shape expected),
    read-only or sharing memory with another."""

def kernels_batch(
    q: FloatArray,
    qd: FloatArray,
    out: Optional[Dict[str, FloatArray]] = None,
    stance: Optional[Stance] = None,
) -> Dict[str, FloatArray]:
    """The kernels at N states, q and qd of shape (N, 18) (read in place), on
    all cores with the GIL released, on level ground (normals world z); each
    key of `kernels` with a leading axis N. stance: one stance set for the
    whole batch, as in `kernels`. out: a dict holding every key with a
    writeable C-contiguous float64 array of that shape (c may be left out),
    written into and returned (no array is created); ValueError if one has the
    wrong shape, is read-only or overlaps another array of the call."""

def mass_matrix_inverse(q: FloatArray) -> FloatArray:
    """M(q)⁻¹, (18, 18), by the generated sparse LᵀDL of M."""

def forward_dynamics(
    q: FloatArray,
    qd: FloatArray,
    tau: FloatArray,
    forces: FloatArray,
    normals: Optional[FloatArray] = None,
) -> FloatArray:
    """q̈ (18,) from M q̈ + V + G = [0₆; τ] + Jᵀ F. tau: (12,) joint torques,
    N·m; forces: (12,) the contact force on each foot, world, N, leg order;
    normals: (12,) as for `kernels` (world z when omitted)."""

def rnea_derivatives(q: FloatArray, qd: FloatArray, qdd: FloatArray) -> Dict[str, FloatArray]:
    """Inverse dynamics with its derivatives: {"tau": (18,) (base rows
    included), "dtau_dq": (18, 18), "dtau_dqd": (18, 18)}; ∂τ/∂q̈ is
    kernels(q, qd)["M"]."""

def forward_dynamics_derivatives(
    q: FloatArray,
    qd: FloatArray,
    tau: FloatArray,
    forces: FloatArray,
    normals: Optional[FloatArray] = None,
) -> Dict[str, FloatArray]:
    """{"qdd": (18,), "dqdd_dq": (18, 18), "dqdd_dqd": (18, 18), "dqdd_dtau":
    (18, 12) (the joint columns of M⁻¹), "dqdd_dforces": (18, 12) (M⁻¹ Jᵀ)},
    with tau and the world-frame forces held; arguments as `forward_dynamics`."""

def stance_map_derivatives(
    q: FloatArray,
    qd: FloatArray,
    betadd: FloatArray,
    normals: Optional[FloatArray] = None,
) -> Dict[str, FloatArray]:
    """All four feet held: {"qdd": (18,) = S β̈ + c for the base accelerations
    betadd (6,), "dqdd_dq": (18, 18) ∂(S β̈ + c)/∂q with β̈ held, "dc_dqd":
    (18, 18) ∂c/∂q̇}; normals (12,) as for `kernels`, held fixed."""

def forward_dynamics_batch(
    q: FloatArray, qd: FloatArray, tau: FloatArray, forces: FloatArray
) -> FloatArray:
    """`forward_dynamics` at N states: q, qd (N, 18), tau, forces (N, 12),
    read in place; level ground; all cores, GIL released. Returns (N, 18)."""

def forward_dynamics_derivatives_batch(
    q: FloatArray, qd: FloatArray, tau: FloatArray, forces: FloatArray
) -> Dict[str, FloatArray]:
    """`forward_dynamics_derivatives` at N states (inputs as
    `forward_dynamics_batch`), each key with a leading axis N; all cores, GIL
    released."""

def stance_map_derivatives_batch(
    q: FloatArray, qd: FloatArray, betadd: FloatArray
) -> Dict[str, FloatArray]:
    """`stance_map_derivatives` at N states: q, qd (N, 18), betadd (N, 6), read
    in place; each key with a leading axis N; level ground; all cores, GIL
    released."""

def simulate(
    scenario: ScenarioSource, law: Optional[str] = None, backend: Optional[str] = None
) -> Dict[str, Dict[str, Any]]:
    """Runs a scenario closed-loop on the built-in simulator, as `pushrec simulate`.
    Returns {"log": column → array with a leading axis over ticks,
    "summary": what summary.json holds}."""

def write_replay(
    path: Union[str, "os.PathLike[str]"],
    scenario: ScenarioSource,
    runs: List[Mapping[str, Any]],
    title: Optional[str] = None,
) -> None:
    """Writes the replay page (replay.html, as `pushrec simulate` writes it)
    of runs recorded elsewhere, e.g. in MuJoCo, on the scenario's ground;
    several runs are drawn overlaid or side by side. Each run: label (str),
    t (N,) s strictly increasing, q (N, 18), force_true (N, 4, 3; ground on
    each foot, world, N); optional force_predicted (N, 4, 3), edge_moments
    (N, 4, N·m), push (N, 3, world, N) (not drawn when absent), base_desired
    (N, 6; default: the first base pose held), push_point (3, base frame;
    default: the scenario's), stance (N, 4: 1 = in the stance set, 0 =
    swinging; default all four) and swing_target (N, 4, 3, world, m) for a
    run that lifts or steps feet. Slip and lift-off are judged as the report
    judges them (a swinging foot is neither). TypeError/ValueError for bad runs, OSError if unwritable."""

class Diagnostics:
    """What one tick did."""

    @property
    def acc_desired(self) -> FloatArray:
        """β̈_d of the PD law (6)."""
    @property
    def acc_admissible(self) -> FloatArray:
        """The admissible β̈ the QP chose (6)."""
    @property
    def forces_predicted(self) -> FloatArray:
        """Contact forces the torques are meant to produce (4×3, world, N)."""
    @property
    def edge_moments(self) -> FloatArray:
        """L¹β̈ + L² (4, N·m) about the stance set's support edges, in the order
        of support_edges (41, 34, 23, 12 with four feet); unused entries 0."""
    @property
    def min_edge_moment(self) -> float:
        """The smallest moment about a support edge, N·m."""
    @property
    def stance(self) -> str:
        """The tick's stance set, the legs on the ground in cycle order ("1234", "123", ...)."""
    @property
    def support_edges(self) -> List[str]:
        """Its support edges, the order of edge_moments ("31": from foot 1 to foot 3)."""
    @property
    def leg_sigma_min(self) -> FloatArray:
        """Least singular value of each leg's 3×3 foot Jacobian (4, m/rad)."""
    @property
    def qp_status(self) -> str:
        """The QP's status ("Solved", ...)."""
    @property
    def qp_iterations(self) -> int:
        """QP iterations."""
    @property
    def fallback(self) -> str:
        """"None", "WithoutStabilityRows", "TorqueRowsOnly", "Hold" or "SafeTorques"."""
    @property
    def error(self) -> Optional[str]:
        """Why the state was refused (safe torques returned), or None."""
    @property
    def qp_time_ns(self) -> int:
        """Wall time of the QP solve(s), ns."""
    @property
    def phase(self) -> Optional[List[str]]:
        """With stepping: each foot's phase this tick, "stance" or "swing" (leg order); else None."""
    @property
    def foothold(self) -> Optional[List[Optional[List[float]]]]:
        """With stepping: per leg the planned foothold [x, y, z] (world, m) of a
        swinging leg, None for the others; else None."""
    @property
    def capture_point(self) -> Optional[List[float]]:
        """With stepping: the instantaneous capture point [x, y] (world, m); else None."""
    @property
    def steps(self) -> Optional[int]:
        """With stepping: steps completed so far; else None."""
    @property
    def step_mode(self) -> Optional[str]:
        """With stepping: "standing", "shifting" or "swinging"; else None."""
    @property
    def step_trigger(self) -> Optional[str]:
        """With stepping: why the last step started ("unloaded LH",
        "capture point", "restore RF"), or None."""
    @property
    def command(self) -> Optional[List[float]]:
        """With [walking]: the command (v_x, v_y, ω_z) the crawl gait walks
        (heading frame, m/s and rad/s); else None."""
    def to_dict(self) -> Dict[str, Any]:
        """The tick as `pushrec serve` answers it (ok, tau, every diagnostic,
        stance and support_edges; with stepping phase, foothold,
        capture_point, steps, step_mode and step_trigger)."""

class Controller:
    """The controller of a scenario, set up as `pushrec serve` sets it up."""

    def __init__(
        self,
        scenario: ScenarioSource,
        law: Optional[str] = None,
        backend: Optional[str] = None,
        stepping: Union[None, bool, Mapping[str, Any]] = None,
    ) -> None:
        """scenario: a TOML path or a dict of the same content; law: "paper",
        "consistent" or "optimal"; backend: "dense" or "clarabel". stepping:
        None runs the step supervisor if the scenario has [stepping]; True
        runs it (the scenario's settings or the defaults); False never; a
        dict gives the [stepping] settings."""
    def tick(
        self,
        q: FloatArray,
        qd: FloatArray,
        base_desired: Optional[FloatArray] = None,
        base_rate_desired: Optional[FloatArray] = None,
        out: Optional[FloatArray] = None,
        stance: Optional[Stance] = None,
        swing_targets: Optional[FloatArray] = None,
        swing_velocities: Optional[FloatArray] = None,
        swing_accelerations: Optional[FloatArray] = None,
        t: Optional[float] = None,
        contact: Optional[Sequence[bool]] = None,
        command: Optional[Sequence[float]] = None,
    ) -> Tuple[FloatArray, Diagnostics]:
        """One tick: joint torques (12, N·m) and the diagnostics (fields
        converted when read). q and qd are read in place. Without
        base_desired, the base pose of the first tick is held. out: a
        writeable float64 array (12,) the torques are written into; it is
        returned as the torques (no array is created). stance: the feet on
        the ground, all four by default; on two feet only the optimal law
        balances (the others: safe torques, Diagnostics.error says why). swing_targets:
        (4, 3), each swing foot's target contact point (world, m; stance feet's
        rows ignored), needed when a foot is in the air; swing_velocities (m/s)
        and swing_accelerations (m/s², feed-forward), (4, 3), default 0. Bad
        input raises before the controller is touched. With stepping and no
        stance, the step supervisor decides the stance set, swing targets and
        base target as `serve` does with [stepping]: t (s; default: ticks
        since its start × the control period), contact (4 bools, the caller's
        contact sensors; default: the supervisor's own stance set), and the
        previous tick's predicted normal forces; see Diagnostics.phase etc.
        With [walking] the crawl gait decides the same way, walking the
        scenario's [[command]] schedule; command: (v_x, v_y, ω_z), heading
        frame, m/s and rad/s, walked from this tick on (beyond the gait's
        speed limit: ValueError naming the limit)."""
    @property
    def stepping(self) -> bool:
        """Whether the step supervisor runs."""
    @property
    def held_target(self) -> Optional[List[float]]:
        """The base pose held when tick gets no base_desired."""
    @property
    def law(self) -> str:
        """The torque law."""
    @property
    def backend(self) -> str:
        """The QP backend."""

def _rust_ns_per_call(
    kind: str,
    q: FloatArray,
    qd: FloatArray,
    scenario: Optional[ScenarioSource] = None,
    repeats: int = 1,
) -> float:
    """Benchmark helper: ns per state of the same call timed in Rust."""

def _rust_ns_each(
    kind: str,
    q: FloatArray,
    qd: FloatArray,
    scenario: Optional[ScenarioSource] = None,
) -> FloatArray:
    """Benchmark helper: ns of each call ("kernels", "tick" or "empty"),
    timed one by one in Rust."""
