"""The mission as frozen data: workspace, regions, object, agents, protocol and run settings.

Defaults are the values of `shared/sim-notes.md`; `spec.py` fills these from YAML.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ltlcraft.logic.formula import Formula


@dataclass(frozen=True, slots=True)
class Region:
    """An area of interest B_r(c): a disc of `radius` metres around `center`."""

    name: str
    center: tuple[float, float]
    radius: float


@dataclass(frozen=True, slots=True)
class Obstacle:
    """Space no robot, footprint or rod may enter: a simple polygon (`vertices`, ≥ 3, convex or
    not; the file's `box` is stored as its four corners) or, with one vertex and `radius` > 0, the
    disc of that radius round it (the file's `circle`)."""

    name: str
    vertices: tuple[tuple[float, float], ...]
    radius: float = 0.0

    @property
    def is_circle(self) -> bool:
        return self.radius > 0.0


@dataclass(frozen=True, slots=True)
class Transition:
    """An explicit edge of the transition system between regions `a` and `b` (both ways), with its
    `cost` (metres; None: the length of the collision-free path between the two centres)."""

    a: str
    b: str
    cost: float | None = None


@dataclass(frozen=True, slots=True)
class Workspace:
    """The arena: an axis-aligned box `[xmin, ymin], [xmax, ymax]` in metres."""

    bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (4.0, 4.0))

    @property
    def diameter(self) -> float:
        """Length of the workspace diagonal, the longest straight drive in it."""
        (x0, y0), (x1, y1) = self.bounds
        return math.hypot(x1 - x0, y1 - y0)


@dataclass(frozen=True, slots=True)
class ObjectParams:
    """The carried object: rest length L0 (m), stiffness k_s (N/m), force bound F̄ (N), torsion k_θ
    (N·m/rad) and the cubic torque coefficient κ: F = F̄ tanh(k_s (L0-L)/F̄), T = k_θ φ (1 + κ φ²)."""

    length: float = 1.0
    stiffness: float = 250.0
    max_force: float = 30.0
    torsion: float = 2.0
    kappa: float = 0.5


@dataclass(frozen=True, slots=True)
class RobotLimits:
    """What one robot's hardware allows (SI units, radians; sim-notes §9): speed (m/s), turn rate
    (rad/s), acceleration (m/s²), turn acceleration (rad/s²), the first-order lag of its wheel
    velocity loop (s), the range ±`joint_limit` of its compliant joint (rad), and the radius of
    its footprint (m), which must stay inside the workspace."""

    max_speed: float = 0.6
    max_turn_rate: float = 1.6
    max_accel: float = 1.0
    max_turn_accel: float = 10.0
    lag: float = 0.05
    joint_limit: float = 1.0472
    radius: float = 0.2


@dataclass(frozen=True, slots=True)
class Agent:
    """One robot: start pose (x, y, θ), whether it leads first, its labelling L_i (region -> the
    services it can provide there), its LTL goal over those services, and its hardware limits
    (the spec's `robot:` section overridden by `agents.ID.robot`).

    `goal` is the parsed formula; `goal_text` the goal as written (what files and traces show;
    defaults to the formula's own text). Built from Python, `goal` may be given as a string: it is
    parsed here (a syntax error raises FormulaSyntaxError) and is its own `goal_text`.
    """

    name: str
    start: tuple[float, float, float]
    leader: bool
    services: tuple[tuple[str, tuple[str, ...]], ...]
    goal: Formula
    goal_text: str = field(default="", compare=False, repr=False)
    robot: RobotLimits = field(default_factory=RobotLimits)

    def __post_init__(self) -> None:
        goal: object = self.goal
        if isinstance(goal, str):
            from ltlcraft.logic.parse import parse

            object.__setattr__(self, "goal_text", goal)
            object.__setattr__(self, "goal", parse(goal))
        elif not self.goal_text:
            object.__setattr__(self, "goal_text", str(goal))

    @property
    def labelling(self) -> dict[str, tuple[str, ...]]:
        """Region name -> services the agent offers there, as a dict for lookups."""
        return dict(self.services)

    @property
    def service_names(self) -> frozenset[str]:
        """Every service the agent offers somewhere: the atoms its goal may use."""
        return frozenset(s for _, ss in self.services for s in ss)


@dataclass(frozen=True, slots=True)
class ProtocolParams:
    """Constants agreed before start, the only shared knowledge: spin frequency f_syn (Hz), spin
    duration t_syn (s), and the racing weights W1 (s/m) and W2 (s) of eq. (10)."""

    f_syn: float = 1.0
    t_syn: float = 3.0
    w1: float = 2.0
    w2: float = 2.4


@dataclass(frozen=True, slots=True)
class Planner:
    """Planner objective: prefix_cost + suffix_weight * suffix_cost."""

    suffix_weight: float = 10.0


@dataclass(frozen=True, slots=True)
class Noise:
    """Standard deviations of each robot's sensor noise: F (N), T (N·m), lateral force (N)."""

    force: float = 0.1
    torque: float = 0.01
    lateral: float = 0.1


@dataclass(frozen=True, slots=True)
class SimSettings:
    """Run settings: step dt (s), trace sample rate (Hz), horizon (s), suffix cycles to complete,
    seed, and sensor noise."""

    dt: float = 0.001
    sample_rate: float = 100.0
    duration: float = 900.0
    cycles: int = 2
    seed: int = 0
    noise: Noise = field(default_factory=Noise)


@dataclass(frozen=True, slots=True)
class Gains:
    """Controller gains and limits (sim-notes §2–5); `controllers:` in a spec overrides any field."""

    # Leader: speed caps (also below the robot's limits), arrival radius (position only, any
    # heading), path feedback gains (lateral 1/m², heading 1/m) and the joint loop (1/s).
    u_max: float = 0.25
    r_max: float = 0.8
    arrive_radius: float = 0.15
    track_lateral: float = 4.0
    track_heading: float = 3.6
    steer_gain: float = 4.0
    # Follower: prescribed-performance law, eq. (9).
    f_d: float = 5.0
    rho_f0: float = 20.0
    rho_f_inf: float = 18.0
    rho_tau0: float = 1.5
    rho_tau_inf: float = 0.2
    funnel_rate: float = 0.5
    k_f: float = 0.15
    k_tau: float = 0.4
    uf_max: float = 0.6
    rf_max: float = 1.5
    filter_tau: float = 0.005
    # Synchronisation: align, spin, detector.
    align_gain: float = 2.0
    align_torque: float = 0.04
    align_hold: float = 1.0
    spin_amplitude: float = 0.25
    detect_a_min: float = 0.2
    # The tone's least share of the window energy white noise does not explain (sim/sync.py).
    detect_ratio: float = 0.85
    detect_confirm: float = 0.15
    # Racing claims.
    claim_c0: float = 1.5
    claim_slot: float = 1.0
    claim_arm: float = 1.3
    # sim-notes give 0.8 N, but a pushing claimer shifts the waiting robot's force by only ~0.81 N:
    # 0.5 N keeps the yield latency (0.07-0.19 s) well inside the 0.5 s slot offset, no false claims.
    claim_force: float = 0.5
    claim_torque: float = 0.08
    claim_lateral: float = 0.15
    claim_hold: float = 0.05


@dataclass(frozen=True, slots=True)
class Tolerances:
    """How far the verifier's physical checks let a trace stray from the model before a sample
    counts as a violation (`verify:` in a spec, `ltlcraft verify --tolerance KEY=VALUE`).

    Absolute slacks: `position` (m; footprints inside the bounds), `length` (m) and `force` (N;
    the recorded L, F against the poses', and F > 0), `joint` (rad), `lateral` (N), `speed`
    (m/s), `turn_rate` (rad/s), `accel` (m/s²), `turn_accel` (rad/s²), `sideways` (m/s; the
    velocity across a robot's heading). `time` is relative: a sample interval may differ from
    the header's period 1/sample_rate by this share of it. `window` (s): velocities are taken
    from poses that far apart (0: consecutive samples), which averages localisation noise out.
    The defaults fit simulated traces (values rounded to 1e-6); `REAL_LOG_TOLERANCES` fits logs.
    """

    position: float = 1e-5
    length: float = 1e-5
    force: float = 1e-3
    joint: float = 1e-4
    lateral: float = 1e-3
    speed: float = 1e-3
    turn_rate: float = 1e-3
    accel: float = 0.05
    turn_accel: float = 0.05
    sideways: float = 1e-3
    time: float = 1e-3
    window: float = 0.0


#: The real-log profile, for robot logs (e.g. rosbag/MCAP input): localisation noise of σ ≈ 1 cm and
#: 1° per pose, velocities from poses 0.5 s apart (σ_v ≈ 0.03 m/s, σ_r ≈ 0.05 rad/s), slacks about
#: five σ of what that noise gives each check, timestamps jittering up to half a period.
REAL_LOG_TOLERANCES = Tolerances(position=0.05, length=0.05, force=10.0, joint=0.12, lateral=1.0, speed=0.15,
                                 turn_rate=0.25, accel=0.5, turn_accel=1.0, sideways=0.15, time=0.5, window=0.5)
#: The unit of each tolerance, for messages and the verifier's output.
TOLERANCE_UNITS: dict[str, str] = {
    "position": "m", "length": "m", "force": "N", "joint": "rad", "lateral": "N", "speed": "m/s",
    "turn_rate": "rad/s", "accel": "m/s²", "turn_accel": "rad/s²", "sideways": "m/s", "time": "× period",
    "window": "s"}
#: Tolerance profiles by name (`ltlcraft verify --profile NAME`).
TOLERANCE_PROFILES: dict[str, Tolerances] = {"sim": Tolerances(), "real-log": REAL_LOG_TOLERANCES}


@dataclass(frozen=True, slots=True)
class Mission:
    """A whole mission file, validated. `source` is the file it came from (for messages); `robot`
    is the file's `robot:` section, the defaults each agent's `robot` starts from; `verify` the
    tolerances of the verifier's physical checks; `obstacles` what the pair must keep clear of, and
    `transitions` the edges of the transition system (empty: every pair of regions, along the
    shortest collision-free path)."""

    name: str
    workspace: Workspace
    regions: tuple[Region, ...]
    object: ObjectParams
    agents: tuple[Agent, ...]
    protocol: ProtocolParams = field(default_factory=ProtocolParams)
    planner: Planner = field(default_factory=Planner)
    simulation: SimSettings = field(default_factory=SimSettings)
    controllers: Gains = field(default_factory=Gains)
    robot: RobotLimits = field(default_factory=RobotLimits)
    version: int = 1
    source: str = ""
    verify: Tolerances = field(default_factory=Tolerances)
    obstacles: tuple[Obstacle, ...] = ()
    transitions: tuple[Transition, ...] = ()

    def region(self, name: str) -> Region:
        """The region called `name`."""
        for r in self.regions:
            if r.name == name:
                return r
        raise KeyError(name)

    def agent(self, name: str) -> Agent:
        """The agent called `name`."""
        for a in self.agents:
            if a.name == name:
                return a
        raise KeyError(name)
