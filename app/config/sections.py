"""The scenario's sections (floor, robot2, robot1, inference, loop, physics): each field's
type, bounds, default and doc in one place, as a pydantic dataclass field."""

from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator

from proactive.config.errors import ScenarioError
from proactive.config.fields import (
    COUNT,
    N_ACTIONS,
    NONNEG,
    POSITIVE,
    UNIT_OPEN,
    Boolean,
    Cell,
    Expect,
    OnFloor,
    ScaleMixture,
    SharedWidths,
    Slope,
    Text,
    Theta,
    Widths,
    _Section,
    _show,
    cell_or,
    cells,
    cells_or,
    checked_dataclass,
    choice,
    floats,
    integer,
    integer_or,
    keys,
    maybe,
    number,
    number_or,
)
from proactive.sim.timing import ROBOTS

POLICIES = ("goal", "repulsive", "attracted", "reactive", "stuck", "theta")


PLANNERS = ("em", "vi")


LIKELIHOODS = ("exact", "outcome")


ESTIMATORS = ("laplace", "pgpe")


ALGORITHMS = ("single", "update", "multi", "batch")


BACKENDS = ("discrete", "physics")


CONES = ("pyramidal", "elliptic")
INTEGRATORS = ("implicitfast", "euler", "rk4")


BONUSES = ("thesis", "info", "variance")


EXPLORATIONS = ("bonus", "thompson", "voi")


PRIOR_WIDTHS = ("fixed", "evidence")


REACTION_PRIORS = ("mixture", "gaussian")


SECTIONS = ("floor", "robot2", "robot1", "inference", "loop", "physics")
"""The scenario's tables, in file (and validation) order; only ``floor`` is required."""


@checked_dataclass
class Patch(_Section):
    """Cells of the floor with their own friction (oil, wet): ``[[floor.patches]]``."""

    SECTION = "floor.patches"

    cells: cells(nonempty=True)
    """The patch's cells (not shelves)."""
    friction: POSITIVE
    """Coefficient of friction between a wheel and the patch, > 0."""
    label: Text = "patch"
    """What it is, for plots and replays ("oil", "wet", ...)."""


def _patch_tables(v: Any) -> Any:
    """[[floor.patches]]: an array of tables {cells, friction, label?} (or Patch objects)
    as Patch objects, each problem naming its patch."""
    if not isinstance(v, (list, tuple)):
        raise ValueError(f"must be an array of tables ([[floor.patches]]), got {_show(v)}")
    out = []
    for i, p in enumerate(v, start=1):
        if isinstance(p, Patch):
            out.append(p)
            continue
        if not isinstance(p, dict):
            raise ValueError(f"patch {i} must be a table with cells and friction, "
                             f"got {_show(p)}")
        try:
            out.append(Patch(**p))
        except ScenarioError as err:
            key = err.key.rpartition(".")[2]
            if err.problem.startswith("missing"):
                raise ValueError(f"patch {i}: missing {key}") from None
            if err.problem.startswith("unknown key"):
                raise ValueError(f"patch {i}: unknown key {key!r} (keys: "
                                 f"{', '.join(keys(Patch))})") from None
            raise ValueError(f"patch {i}: {key} {err.problem}") from None
    return tuple(out)


def _one_patch_per_cell(v: tuple[Patch, ...]) -> tuple[Patch, ...]:
    seen: dict[int, int] = {}
    for i, p in enumerate(v, start=1):
        for c in p.cells:
            if c in seen:
                raise ValueError(f"cell {c} is in patch {seen[c]} and patch {i}")
            seen[c] = i
    return v


Patches = Annotated[tuple[Patch, ...], BeforeValidator(_patch_tables),
                    AfterValidator(_one_patch_per_cell), OnFloor(),
                    Expect("an array of tables ([[floor.patches]])")]


@checked_dataclass
class Floor(_Section):
    """The factory floor: a rows x cols grid of cells, cell 0 north-west, row-major."""

    SECTION = "floor"

    rows: COUNT
    """Number of rows, north to south (>= 1; rows * cols >= 2). Required."""
    cols: COUNT
    """Number of columns, west to east (>= 1). Required."""
    obstacles: cells() = ()
    """Hazard cells; they are sinks: a robot that enters one stays there forever."""
    shelves: cells() = ()
    """Blocking cells: a move into one is a Stay; never occupied."""
    slip: number(ge=0, le=1) = 0.2
    """Total perpendicular slip probability of a move, in [0, 1] (Table 2.1: 0.2); the
    robots on wheels (wheeled, diffdrive) do not use it (their slips come from the
    floor's friction)."""
    cell_size: POSITIVE = 0.5
    """Side of one cell in metres (physics backend), > 0."""
    friction: POSITIVE = 1.0
    """Coefficient of friction between a wheel and the floor, > 0 (physics.robot =
    "wheeled" or "diffdrive"; the gantry never touches the floor)."""
    patches: Patches = ()
    """[[floor.patches]] tables: ``cells``, ``friction`` (> 0) and an optional ``label``:
    cells with their own friction (oil, wet), drawn in replays and videos; physics only
    (robots on wheels slip on them; the gantry does not touch the floor)."""
    slope: Slope = (0.0, 0.0)
    """Grade of the floor (rise over run) towards East and towards North, each within
    +-0.25: gravity pulls the robots downhill; physics only (the nominal model and the
    replays draw the floor level)."""

    @property
    def n(self) -> int:
        """Number of cells, rows * cols."""
        return self.rows * self.cols


@checked_dataclass
class Robot2(_Section):
    """The uncontrollable robot: its hidden policy is the ground truth for evaluation."""

    SECTION = "robot2"

    policy: choice(*POLICIES) = "goal"
    """Hidden policy: goal | repulsive | attracted | reactive | stuck | theta
    (docs/architecture.md §4; reactive: repulsive's goal-fitted fixed weights with
    ``mobile_theta`` taken as given, each sign its own, so robot2 may step aside, flee or
    approach when robot1 comes close)."""
    goal: maybe(Cell) = None
    """robot2's goal cell; None (absent) is cols - 1, the north-east corner."""
    temperature: NONNEG = 0.0
    """Softmax temperature of the hidden policy, >= 0; 0 takes the argmax."""
    gamma: UNIT_OPEN = 0.9
    """Discount of robot2's own value iteration, in (0, 1)."""
    start: cell_or("uniform") = "uniform"
    """Start cell of every trajectory, or "uniform" over all cells but shelves (hazards
    included, as in the thesis's Fig. 2.2)."""
    stuck_cells: cells() = ()
    """Cells where robot2 Stays with probability 1 (policy "stuck", which needs them)."""
    kernels: cells_or("all") = "all"
    """Centres of the fixed kernels of the theta/repulsive/attracted/reactive policies: "all"
    or cells."""
    sigma: POSITIVE = 2.0
    """Width of those kernels, > 0 (Table 3.1: 2.0)."""
    mobile_sigma: POSITIVE = 1.0
    """Width of the mobile kernel centred on robot1, > 0 (Table 3.1: 1.0)."""
    mobile_theta: floats(N_ACTIONS) = (0.0, -0.9, -0.9, -0.9, -0.9)
    """Mobile-kernel weights for Stay, North, South, East, West (Table 3.1); 5 numbers."""
    theta: maybe(Theta) = None
    """Policy "theta": K*5 weights, kernel-major (index l*5 + a), K = number of kernels."""


@checked_dataclass
class Robot1(_Section):
    """The controllable robot (two-robot scenarios only)."""

    SECTION = "robot1"

    start: maybe(cell_or("uniform")) = None
    """Start cell, or "uniform" (with robot2's start, uniform over distinct cell pairs);
    None (absent) is n - 1, the south-east corner."""
    goal: Cell = 0
    """Goal cell: reward 1 for Stay on it."""
    planner: choice(*PLANNERS) = "vi"
    """Planner: vi (value iteration: exact on any floor) | em (Toussaint & Storkey, the
    thesis's: a plan over ``horizon`` steps, which must reach the goal)."""
    gamma: UNIT_OPEN = 0.9
    """Discount, in (0, 1) (Table 3.2: 0.9)."""
    em_iterations: maybe(COUNT) = None
    """EM iterations Z, >= 1 (Table 3.2: 100); None (absent) is max(100, 2 * horizon)
    (app/config/reach.py)."""
    horizon: maybe(COUNT) = None
    """EM planning horizon H, >= 1 (Table 3.2: 15), at least robot1's moves from its
    farthest start to its goal plus one (the Stay there; planner "em"); None (absent) is
    those moves + 1 + 2 (waiting on robot2) + ceil(2 * floor.slip * moves) (two moves a
    slip; app/config/reach.py)."""
    em_tolerance: NONNEG = 1e-3
    """EM stops early once an iteration raises the reward likelihood by less than this
    fraction of it, >= 0 (0: always Z iterations, as the thesis; its scenarios set 0)."""


@checked_dataclass
class Inference(_Section):
    """How robot1 infers robot2's policy (Ch. 2 and 4)."""

    SECTION = "inference"

    kernels: cells_or("all") = "all"
    """Centres of the fixed Gaussian kernels: "all" (every cell) or a list of cells."""
    sigma: Widths = 1.1
    """Kernel width sigma_l, > 0 (Table 2.2: 1.1): one number for every kernel, or one per
    kernel listed in ``kernels`` (kernels of several sizes, App. A.2)."""
    mobile_kernel: maybe(Boolean) = None
    """Add the mobile kernel centred on robot1's cell (§3.2.1), so that robot1 can learn
    how robot2 reacts to it; needs [robot1].  None (absent): true where there is a
    [robot1], false otherwise."""
    mobile_sigma: Widths = (0.5, 1.0, 2.0)
    """Widths of the mobile kernels, one kernel each, each > 0 (a number: one kernel): the
    default's three let robot2 react to robot1 only when it is next to it, or from
    further away, without the scenario knowing which."""
    temperature: POSITIVE = 0.1
    """Temperature kappa of the inferred policy (Eq. 2.4), > 0."""
    likelihood: choice(*LIKELIHOODS) = "exact"
    """exact (hidden action summed out) | outcome (the thesis's Eq. 2.10)."""
    estimator: choice(*ESTIMATORS) = "laplace"
    """laplace (MAP + curvature) | pgpe (the thesis's Sect. 2.3.1)."""
    samples: COUNT = 5000
    """PGPE samples m per iteration, >= 1."""
    step: number_or("auto", gt=0) = 1e-5
    """PGPE step lambda, > 0, or "auto" (Eq. 4.4)."""
    step_scale: POSITIVE = 10.0
    """Gamma of Eq. 4.4 (used when step = "auto"), > 0."""
    momentum: number(ge=0, lt=1) = 0.0
    """PGPE momentum eta, in [0, 1)."""
    mu0: number() = 0.0
    """Prior / initial parameter mean."""
    nu0: POSITIVE = 1.0
    """Prior / initial parameter standard deviation, > 0."""
    reaction_prior: choice(*REACTION_PRIORS) = "mixture"
    """The prior of robot2's reaction to robot1 (the mobile kernel's weights): mixture (a
    scale mixture of a spike at 0 -- robot2 ignores robot1 -- and Gaussians of the widths
    ``reaction_widths``, weighed by their evidence: the default, so that robot1 believes
    a strong reaction possible until it has looked; laplace only) | gaussian (the
    thesis's: N(mu0, nu0^2), like every other weight)."""
    reaction_widths: ScaleMixture = (0.0, 1.0, 3.0, 10.0, 30.0)
    """reaction_prior = "mixture": the components' widths in logits -- how far robot2's
    preference between staying next to robot1 and stepping away from it may shift --
    whatever the temperature and mobile_sigma, each >= 0 (0: the spike); equally likely
    before any data."""
    shared_widths: SharedWidths = (3.0, 10.0, 30.0)
    """reaction_prior = "mixture": the widths in logits of further components in which a
    mobile kernel's five action weights share one strength of reaction -- how much robot2
    avoids or seeks robot1, with small per-action offsets (correlation
    ``shared_correlation``) -- beside the independent ones of ``reaction_widths``, equally
    likely before any data; [] for none (on the development floors they let voi find a
    robot2 that steps out of robot1's way move after move; docs/results/active.md)."""
    shared_correlation: number(gt=0, lt=1) = 0.99
    """reaction_prior = "mixture": the correlation of a mobile kernel's five action weights
    in the shared-strength components, in (0, 1) (0.99 measured better than 0.95 on the
    development floors)."""
    prior_width: choice(*PRIOR_WIDTHS) = "fixed"
    """reaction_prior = "gaussian": fixed (the prior is N(mu0, nu0^2), the thesis's) |
    evidence (laplace: the width of the fixed kernels' weights is re-estimated from the
    data at every fit by empirical Bayes, starting from nu0; the mobile kernels' keep
    theirs).  The scale mixture keeps nu0 for the fixed kernels' weights."""
    nu_min: NONNEG = 0.2
    """Lower bound on parameter standard deviations (Eq. 2.12), >= 0."""
    history: COUNT = 60
    """Moving-average buffer Lambda of HIST(L), >= 1."""
    tolerance: NONNEG = 0.001
    """Termination when the change of HIST(L) is below zeta, >= 0."""
    min_iterations: COUNT = 120
    """Iterations before termination may trigger, >= 1."""
    max_iterations: COUNT = 5000
    """Hard cap on iterations, >= min_iterations."""
    known_threshold: NONNEG = 0.4
    """vartheta of Eq. 4.2: a parameter is unknown when nu_w > vartheta, >= 0."""
    prior_start: Boolean = True
    """laplace + exact: also start Newton from the prior mean (theta = mu0), besides the
    outcome fit and the last posterior, and keep the best posterior of all starts (false:
    faster, but on ch2 and ch4-multi it ends in worse modes; docs/results)."""


@checked_dataclass
class Loop(_Section):
    """The closed loop around inference (Alg. 1, 3, 4, or one batch of data)."""

    SECTION = "loop"

    algorithm: choice(*ALGORITHMS) = "batch"
    """single (Alg. 1) | update (Alg. 3) | multi (Alg. 4, needs [robot1]) | batch (one data set)."""
    batches: COUNT = 1
    """Number of batches B, >= 1."""
    trajectories: COUNT = 5000
    """Trajectories per batch, >= 1."""
    length: COUNT = 10
    """Steps per trajectory tau, >= 1."""
    active: Boolean = True
    """Exploration (multi: loop.exploration) or uncertainty-driven starts (single, update);
    false is the passive arm."""
    exploration: choice(*EXPLORATIONS) = "voi"
    """How the active multi-robot arm explores: bonus (plan with a reward bonus, of kind
    loop.bonus) | thompson (plan against robot2's policy at a draw from the posterior) |
    voi (value of information: a few trajectories probe robot2 only while what they could
    reveal may change robot1's plan and is worth more than it costs; planner/voi.py)."""
    first_plan: choice("predictive", "bayes") = "bayes"
    """multi, passive and voi: robot1's plan before any data: bayes (the default: the plan
    best on average over draws of robot2 from the prior -- its own motion's weights as well
    as its reaction's -- among that plan and the draws' own optimal plans; planner/bayes.py;
    voi's first hypotheses are draws of every weight too) | predictive (the plan against
    the prior's predictive policy, the uniform one for mu0 = 0: the thesis's; its first
    batch shows voi robot2's reaction only by chance)."""
    hypotheses: COUNT = 8
    """voi: weighted hypotheses of robot2 drawn from robot1's belief, stratified by the
    scale mixture's components, that the value of information is computed over, >= 1."""
    probes: integer_or("auto", ge=0) = "auto"
    """voi: trajectories of a batch that probe when the batch explores (the rest follow
    the exploit plan), >= 0; 0: the whole batch; "auto": the value of information chooses,
    batch by batch, among 1, 2, 4, ... and the whole batch (up to loop.exploit_share's
    cap)."""
    probe: choice("plan", "look", "glance") = "glance"
    """voi: how a probe trajectory follows its candidate (a hypothesis's optimal plan, or
    a plan that only goes to stand next to robot2): plan (for its whole length) | look
    (until it has taken a step next to robot2, then the exploit plan: a failed look
    costs the way there and back, not the trajectory) | glance (a look whose step next to
    robot2 is already the exploit plan's: robot2's reaction shows all the same, and
    robot1 never bets on it by stepping towards robot2; on the development floors look
    lost to it)."""
    exploit_share: number(ge=0, le=1) = 0.6
    """voi: the least share of an exploring batch's trajectories that follow the exploit
    plan (the task), in [0, 1]: caps the probes (a fixed number and "auto"'s choice) at
    trajectories - ceil(share x trajectories), so that 0.6 keeps 3 of 5 on the task."""
    voi_tolerance: NONNEG = 0.1
    """voi: explore only while the expected value of perfect information, summed over the
    batches left, exceeds this fraction of one batch's exploit value, >= 0 (on the
    development floors 0.02 and 0.3 both lost to 0.1; docs/results/active.md)."""
    goal_drop: maybe(number(ge=0, le=1)) = None
    """voi: the most an exploring batch's probes may lower its chance of reaching robot1's
    goal below the exploit plan's, under any of the hypotheses, in [0, 1] (0.1: a tenth of
    the batch's trajectories); None (absent): no limit, the default (at 0.1 fewer floors
    fall below passive's least goal probability, but voi loses more, and on corridor-bay
    it never explores; docs/results/active.md)."""
    bonus: choice(*BONUSES) = "variance"
    """Bonus of the active multi-robot arm: thesis (Eq. 4.5, Omega over unknown
    parameters) | info (expected information gain about theta from robot2's next move) |
    variance (expected reduction of the policy's posterior variance summed over states)."""
    bonus_weight: NONNEG = 1.0
    """epsilon of Eq. 4.5, >= 0."""
    backend: choice(*BACKENDS) = "discrete"
    """discrete (sampled T) | physics (MuJoCo)."""
    trials: COUNT = 1
    """Independent trials (sweeps), >= 1."""


@checked_dataclass
class Physics(_Section):
    """The MuJoCo backend (loop.backend = "physics" and ``calibrate``); see sim/physics.py."""

    SECTION = "physics"

    move_time: maybe(POSITIVE) = None
    """Seconds one grid move takes (departure, drive, settling), > 0; robots on wheels need
    at least their least move time (its wheels' peak acceleration at most 2 m/s^2); None
    (absent) is the robot's own: 1.0 for the gantry, the least move time rounded up to a
    half second for the robots on wheels (2.0 wheeled, 3.0 diffdrive on 0.5 m cells;
    sim/timing.py)."""
    timestep: maybe(POSITIVE) = None
    """Physics step in seconds, > 0 and at most move_time / 20 (robots on wheels: at most
    0.005); None (absent) is min(0.005, move_time / 20)."""
    frame_rate: POSITIVE = 20.0
    """Rate (Hz) at which robot poses are recorded for replays, > 0 and at most 1 / timestep."""
    max_force: POSITIVE = 100.0
    """Force limit (N) of each drive axis of a robot, > 0."""
    disturbance: NONNEG = 1.0
    """Scale of the slip shove, >= 0: 1 is the shove sized to carry a robot into the
    perpendicular neighbour cell (it happens with probability floor.slip); 0 turns slips off."""
    noise: NONNEG = 0.05
    """Standard deviation of the small random force on every robot, as a fraction of
    max_force, >= 0."""
    calibration_samples: COUNT = 800
    """Physics moves per (cell class, action) when calibrating T, >= 1 (800 gives +-0.03 on
    interior rates at 95%)."""
    threads: integer(ge=0) = 0
    """Simulation threads (one MjData each), >= 0; 0 uses one per CPU core."""
    cache: Text = "~/.cache/proactive/calibration"
    """Folder of cached calibrations (keyed by a hash of floor and physics); "" disables."""
    robot_xml: Text = ""
    """The robot MJCF (a path; relative paths start at the working directory); "" is the
    bundled model of ``robot``."""
    robot: choice(*ROBOTS) = "gantry"
    """gantry (models/robot.xml: a holonomic base on slide joints above the floor; slips
    are drawn with probability floor.slip) | wheeled (models/wheeled.xml: a free chassis
    on four steered wheels in contact with the floor; slips come from the floor's
    friction and a slowly varying disturbance, and floor.slip and disturbance are
    ignored; it needs move_time of about 1.85 s or more on 0.5 m cells) | diffdrive
    (models/diffdrive.xml: the same, on two driven wheels and two casters: it turns on
    the spot to go North or South and back after; move_time of about 2.9 s or more)."""
    payload: NONNEG = 2.0
    """wheeled, diffdrive: the most payload (kg) a move carries; each of the ``variants``
    models carries an even share of 0 .. payload, >= 0."""
    wheel_friction_spread: number(ge=0, lt=1) = 0.2
    """wheeled, diffdrive: the variants' tyres scale every floor friction by factors
    spread evenly over 1 +- this, in [0, 1)."""
    variants: COUNT = 8
    """wheeled, diffdrive: model variants (payload, tyre) in the fixed pool a move draws
    from, >= 1."""
    cone: choice(*CONES) = "pyramidal"
    """MuJoCo's friction cone: pyramidal (its default) | elliptic (a check that outcome
    rates are physics, not solver artefacts)."""
    integrator: choice(*INTEGRATORS) = "implicitfast"
    """MuJoCo's integrator: implicitfast (the default: of the three, the closest at 5 ms to
    a 1.25 ms step on a wheel's oil contact) | euler | rk4 (checks that outcome rates are
    physics, not solver artefacts; experiments/wheeled_floor.py)."""


_SECTION_TYPES: dict[str, type] = {
    "floor": Floor, "robot2": Robot2, "robot1": Robot1, "inference": Inference, "loop": Loop,
    "physics": Physics,
}
