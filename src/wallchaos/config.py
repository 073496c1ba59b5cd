"""Every tuning constant of the package, in one place.

None of these change the model: they are tolerances that decide degenerate geometry
(a point exactly on a sector edge, a segment exactly parallel to an edge ray) the same
way in the fast kernel and the naive reference, and sizes that trade memory for speed.
"""

# --- Geometry tolerances (sensor) -------------------------------------------------------

#: A segment whose direction makes a sine below this with an edge ray is treated as
#: parallel to it; the general intersection formula divides by that sine.
PARALLEL_SIN = 1e-12

#: A parallel segment closer than this (relative to the sensor range R) to the line of
#: an edge ray is treated as lying on it, and is seen at its point nearest the robot.
COLLINEAR_REL = 1e-14

#: Segment parameters u in [-U_SLACK, 1 + U_SLACK] count as on the segment for the edge
#: intersections, so that a vertex lying exactly on an edge ray is seen whatever the
#: rounding of u (both neighbouring segments would otherwise be allowed to miss it).
U_SLACK = 1e-12

#: A point whose direction is within this angle (radians) beyond an edge ray counts as
#: inside the sector: a point lying on an edge ray in exact arithmetic (a vertex straight
#: above the robot at Φ = π/2, say, where cos Φ rounds to 6e-17) is then seen whatever the
#: rounding.
ANGLE_SLACK = 1e-15

#: A wall point closer to the robot than this (relative to R) is the robot's own
#: position, which belongs to the sector whatever its direction (MODEL.md).
ON_ROBOT_REL = 1e-13

#: Relative safety margin used when culling: a segment is skipped only when a lower
#: bound of its distance exceeds the best reading so far by this factor, so that
#: culling never changes the result, even by rounding.
CULL_SLACK = 1e-9

#: Absolute margin (relative to R) of the sector-cone culling test: a box is dismissed as
#: outside the cone only when it is clear of an edge line by more than this.
CONE_SLACK = 1e-9

# --- Spatial hash ------------------------------------------------------------------------

#: Target edge of a hash cell, as a fraction of the sensor range R.
CELL_FRACTION = 0.5

#: A cell lists subtrees of the segment tree no wider than this fraction of R (or single
#: segments): large enough that a cell lists few entries, small enough that an entry
#: far from the robot is dismissed by one box test.
ENTRY_EXTENT = 0.5

#: Most cells in a hash; a larger wall (a big arena) gets coarser cells.
MAX_CELLS = 65_536

# --- Batches -----------------------------------------------------------------------------

#: Section points one run may buffer before the batch driver collects them and resumes
#: the run, whatever the run's length.
SECTION_BUFFER = 1_000_000

#: Section points buffered over all runs in flight (33 bytes each): the batch driver
#: hands the kernel no more runs at once than fit.
BUFFER_POINTS = 4_000_000

#: RK4 steps per thread between two returns of the batch kernel (about a second of
#: work), so that long runs report progress and a buffer can be emptied.
STEPS_PER_CALL = 2_000_000

# --- Sweeps (chunking and the store) ---------------------------------------------------

#: RK4 steps one chunk of a sweep aims at, per thread computing it (about 5-10 s of one
#: core): a chunk's fixed cost (a Dask task, about 1 ms; writing its compressed file,
#: tens of ms) then stays below about 1 % of its work.
CHUNK_STEPS = 20_000_000

#: Smallest chunk, in RK4 steps per thread, the automatic rule makes when it cuts a small
#: grid finer to spread it over the workers.
MIN_CHUNK_STEPS = 2_000_000

#: Chunks per worker the automatic rule aims at, at least, for load balance and so that
#: an interrupted sweep loses little work.
CHUNKS_PER_WORKER = 4

#: zlib level of the store's chunk files (1 is fast and already shrinks the NaN padding
#: of the section variables to almost nothing).
STORE_COMPLEVEL = 1

# --- Chaos measures (wallchaos.measures) ----------------------------------------------------
# Defaults of the measurements; none of them changes the model. The sweep records
# ("regime", "lyapunov") use these values, since a record sees nothing but its RunContext.

#: Initial (and renormalised) separation d0 of the two-trajectory Lyapunov method, in
#: state units (x, y in lengths, θ in radians). Small enough that the two trajectories
#: rarely straddle a switch of the sensed point within one RK4 stage (a probability
#: proportional to d0), large enough that x ~ 10^3 keeps its digits (ulp(3000) ~ 5e-13).
LYAP_D0 = 1e-8

#: d0 of the two-trajectory exponents with located switches (method="events": the single
#: robot's, the sweeps' ``lyapunov`` record, the convergence study's λ⊥, the swarm's). The
#: event-located steps carry small errors that are not smooth in the state (a graded piece
#: beside a disc's tangency, a switch stepped over, the feature picked a hair further on): a
#: reference and a copy that take different pieces differ by them, so a separation of 1e-8
#: is kicked apart. The single robot on the square at Δt = 0.1 (T = 3000): λ = 0.334, 0.021,
#: 0.004 from d0 = 1e-8, 1e-6, 1e-4 at Φ = 0.3π and 0.313, 0.043, 0.008 at 0.4π, against
#: |λ| < 0.001 from every d0 at Δt = 0.05; the study's dense swarm (square, π/2, 16 robots on
#: 4 periods) gives 1.05, 0.74, 0.67, 0.51 at Δt = 0.1 … 0.0125 from 1e-8 and 0.27 ± 0.01 at
#: every Δt from 1e-4 (docs/flow.md, *d0 and the event steps' floor*; docs/swarm.md, *How far
#: apart the two trajectories start*). A chaotic run's exponent is the same from either
#: (sawtooth 121π/128: 0.0698 from 1e-8, 1e-6 and 1e-4 at Δt = 0.1).
LYAP_EVENTS_D0 = 1e-4

#: Time between renormalisations of the separation (rounded to whole RK4 steps).
LYAP_RENORM = 1.0

#: The first perturbation of the copy, in (x, y, θ) (normalised when used).
LYAP_PERTURBATION = (1.0, 1.0, 1.0)

#: |λ| below this (per unit time) counts as zero when a sign is read off an exponent:
#: the finite-time estimate of a neutral direction decays like log(C)/T, ~1e-3 at T = 2100.
LYAP_ZERO = 5e-3

#: RK4 steps the section map may take to reach the next forward crossing before it
#: reports that the run left the section (a robot that stopped following the wall).
SECTION_MAP_MAX_STEPS = 100_000

#: Absolute tolerance of period detection: section points (y in lengths, θ in radians)
#: closer than this in both coordinates are the same point when a run's regime is read
#: (`periods.detect_period`, `classify`). The fixed-step model jitters
#: flow-periodic orbits by up to a few 1e-2 through the phase of the step grid.
PERIOD_TOL = 0.05

#: Fewest post-transient section points a run needs to be classified at all.
MIN_SECTION_POINTS = 16

#: 0–1 test (Gottwald–Melbourne): number of random frequencies c, their range, the
#: seed, and n_cut as a fraction of the series length.
ZERO_ONE_N_C = 100
ZERO_ONE_C_RANGE = (0.2 * 3.141592653589793, 0.8 * 3.141592653589793)
ZERO_ONE_SEED = 20240601
ZERO_ONE_N_CUT = 0.1

#: K from the 0–1 test at or above this reads as chaotic (K ~ 0 regular, K ~ 1 chaotic).
ZERO_ONE_CHAOTIC = 0.5

#: Two post-transient section clouds are the same attractor when the 90 % quantile of
#: the nearest-neighbour distances (max-norm over y and θ) from each to the other is
#: below this (basins of attraction, attractor jumps at bifurcation points).
ATTRACTOR_TOL = 0.1

#: Points of a section cloud kept (evenly, the last ones) when clouds are compared.
ATTRACTOR_POINTS = 256

# --- Figures and their measures (wallchaos.measures) -------------------------------------

#: Two section values closer than this (length for y, radians for θ) count as the same
#: value when counting distinct values and reading a bifurcation diagram's periods
#: (`periods.series_periods`). A settled periodic orbit
#: repeats its section values to about 1e-11 (RK4, Δt = 0.1); the narrowest aperiodic
#: channels seen span 1e-5 with a few hundred values, so neighbours lie 1e-7 apart.
DISTINCT_TOL = 1e-8

#: Longest period looked for (regime classification and bifurcation diagrams alike): a
#: run whose section values repeat with no period up to this is reported as aperiodic
#: (period 0).
MAX_PERIOD = 64

#: Two runs of one Φ column land on the same attractor when the Hausdorff distance
#: between their section value sets is at most ATTRACTOR_ABS + ATTRACTOR_REL times the
#: larger of their spreads (a finite sample of one chaotic band has gaps of about that).
ATTRACTOR_ABS = 1e-3
ATTRACTOR_REL = 0.25

#: Gaps wider than this (length for y, radians for θ) between the sorted values of one Φ
#: column separate two bands of a bifurcation diagram (period doubling splits bands).
BAND_GAP = 0.02

#: Rows of the per-column density histogram drawn for a bifurcation diagram.
DENSITY_BINS = 480

# --- Engine: integration runners (wallchaos.integrate) ----------------------------------

#: simulate() refuses, before any work, a run whose stored states would take more than
#: this fraction of the memory available (MemAvailable), naming every=K and section().
SIMULATE_MEMORY_FRACTION = 0.5

# --- The explorer in the browser (wallchaos.explore) -------------------------------------

#: Run length of the explorer's current run (section, cobweb, exponent, regime): the paper's T.
EXPLORE_T_MAX = 3000.0

#: RK4 steps of the current run's trajectory sent to the page for the animation and the path
#: (the first ones, from the initial state): 300 time units at Δt = 0.1.
EXPLORE_PATH_STEPS = 3000

#: Run length of every run of the explorer's bifurcation diagram. Shorter than the paper's
#: 3000 so that a 512 × 9 diagram is drawn within 10 s on 2 cores (about 6 s measured); the
#: 30 % transient leaves about 40 section points per run on a wall of period 10.
EXPLORE_DIAGRAM_T_MAX = 600.0

#: Φ columns of a full-resolution diagram, and the Φ columns computed per streamed chunk
#: (9 runs each: small enough that the first chunk arrives well within 1 s).
EXPLORE_PHI_COUNT = 512
EXPLORE_CHUNK_COLUMNS = 16

#: Limits on the work of one request (named in the message that refuses more).
EXPLORE_MAX_RUN_STEPS = 300_000
EXPLORE_MAX_PHI_COUNT = 512
EXPLORE_MAX_DIAGRAM_STEPS = 30_000
EXPLORE_MAX_WALL_POINTS = 2_000

# --- Event-located integration (wallchaos.integrate.events) ------------------------------

#: Sub-steps allowed in one grid step before the rest of the step is taken whole (and
#: counted as unlocated): a guard against a switch that the sensor's slack keeps
#: re-detecting. Reached at corners where two switching surfaces meet (the triangle at
#: 3π/16: its valley vertex on the left edge ray while that ray grazes the next segment),
#: where a step is crossed by cycles of relabelling, an escape and a short piece; 64 left
#: the last 0.08 of such a step to one unlocated piece there.
EVENT_MAX_PIECES = 256

#: Iterations of the root finder (Chandrupatla's: interpolation or bisection, about
#: bisection's count at worst): enough to shrink any bracket to ulps.
EVENT_ROOT_ITER = 200

#: A reading that changes by more than this (relative to R) at a switch has jumped (a
#: candidate for Filippov sliding).
EVENT_JUMP = 1e-9

#: The heading turn (rad) that puts a sliding vertex just inside or outside the sector, to
#: ask the sensor what each side of the sliding surface sees: far above rounding, far
#: below any feature's size.
EVENT_SIDE_TURN = 1e-10

#: A ray crossing this close to a segment end (relative to the segment's length) is at it.
EVENT_AT_END = 1e-7

#: A switch can start a slide on "vertex q on an edge ray" only where q is this close (rad)
#: to an edge ray. Where a segment's closest point reaches its end inside the sector, the
#: vertex becomes the seen feature with a continuous reading; the far side, sensed with the
#: heading turned so that q lies just outside the sector, is then a different heading's
#: reading, and a slide was started on it (the sine at 0.6π: a copy 1e-8 away slid where
#: the reference passed the vertex, 0.09 apart after one time unit). Far above the located
#: switch's offset (ulps) and an edge crossing taken at a segment end (EVENT_AT_END), far
#: below any angle of the walls.
EVENT_ON_RAY = 1e-5

#: Sub-steps in a row that make no progress before a corner is stepped over with the
#: exact sensor, and the length of that step (relative to Δt): its first-order error is
#: below rounding.
EVENT_STALL = 3
EVENT_ESCAPE = 1e-9

#: Pairs of sensor probes (at τ/2 and at τ(1 − gap)) before a located switch, for a change
#: that no RK4 stage saw.
EVENT_PROBES = 3
EVENT_PROBE_GAP = 1e-7

#: Largest τ·|∂θ̇/∂θ| of one sub-step on a stiff piece, at Δt = EVENT_STIFF_DT and in
#: proportion to Δt below it (at most EVENT_STIFF_MAX). Where an edge ray grazes the
#: segment's line the reading's θ-derivative is s·|cot β| (β the angle between them), so the
#: held field is stiff (|∂θ̇/∂θ| ≈ 94 at the sawtooth's Φ = π/64): beyond hλ ≈ −2.8 an RK4
#: sub-step is unstable, and already at Δt = 0.05 it overshoots θ and loses the wall. The
#: sliding field (the bearing rate of a vertex at distance r) has |∂θ̇/∂θ| ≈ v/r. Such
#: pieces are cut; the bound shrinks with Δt so that the cut pieces, too, have a length in
#: proportion to Δt and the method stays fourth order.
EVENT_STIFF = 0.25
EVENT_STIFF_DT = 0.1
EVENT_STIFF_MAX = 1.0
#: At most this many stiff pieces per step (stable up to |∂θ̇/∂θ|·Δt ≈ 2.8·16).
EVENT_STIFF_PIECES = 16
#: Relative step of the forward difference that estimates ∂θ̇/∂θ there.
EVENT_STIFF_FD = 1e-7

# --- Swarms (wallchaos.swarm, wallchaos.model.discs) -------------------------------------

#: A robot's body radius ρ when none is given (MODEL.md, "A swarm").
SWARM_RADIUS = 0.25

#: Random placement puts robots in the band from SWARM_BAND[0] to SWARM_BAND[1] below the
#: wall's lowest point (a robot starting there sees the wall or nothing, as one robot does).
SWARM_BAND = (3.0, 0.5)

#: The cell list is built once per step for a search radius R + ρ + 2·v·Δt; this relative
#: margin on it absorbs the rounding of positions into cells (it only adds candidates).
SWARM_SKIN_REL = 1e-6

#: A robot j is skipped without evaluating its disc when its distance lower bound exceeds
#: the best reading so far by this relative margin (rounding of the exact candidates is
#: ~1e-16, so skipping never changes the answer, whatever order robots are visited in).
SWARM_CULL_SLACK = 1e-9

#: Soft repulsion velocities are summed in fixed point with this many units per length/time
#: (2^40: resolution 9.1e-13), because integer sums do not depend on the order of the
#: neighbours, and so neither does the result (permutations, thread counts, cell lists).
SWARM_REPULSION_SCALE = 2.0 ** 40

#: Recorded values per variable held in memory before a chunk is written out (streaming).
SWARM_RECORD_VALUES = 1_000_000

#: Section crossings buffered per robot between two flushes.
SWARM_CROSS_CAP = 8

#: The cell list's cells are the search radius divided by this (m) on a side, and a
#: robot's search visits m cells either way: finer cells visit less area beyond the
#: radius ((2m + 1)/(2m) of it in x instead of 3/2) for more, emptier cells.
SWARM_CELL_SPLIT = 2

#: Swarms of fewer robots than this run each step on one thread: a step of a few hundred
#: robots costs less than starting four parallel regions and waiting at their barriers.
SWARM_PARALLEL_MIN = 512

#: Robots per domain of a swarm step (swarm/step.py ``_cut``), on any number of threads:
#: few enough that a domain's rows stay in a core's L2 cache through the step's four
#: stages. 0 cuts a step only per thread.
SWARM_TILE = 256

#: An edge ray that misses a disc by at most this much relative to the distance along the
#: ray (|h| <= ρ + SWARM_RAY_SLACK·b) touches it: a point disc lying on an edge ray in exact
#: arithmetic is then seen whatever the rounding, as ANGLE_SLACK does for wall points.
SWARM_RAY_SLACK = 4e-15


# --- Hybrid runs: real and virtual robots over MQTT (wallchaos.hybrid, docs/hybrid.md) ----

#: Version of the JSON payloads; a message with any other "schema" is rejected.
#: 2: the batched topics (``batch/pose``, ``batch/scan``, ``batch/live``) and ``batch`` in ``register``.
HYBRID_SCHEMA = 2

#: Topic prefix: every topic of a run is <prefix>/<run>/...
HYBRID_PREFIX = "wallchaos"

#: Largest accepted payload in bytes (a pose is ~150): anything bigger is rejected unread.
HYBRID_MAX_PAYLOAD = 4096
#: A batched message (poses or heartbeats of many robots) may add this many bytes per real
#: robot of the run (a pose entry is ~60) to HYBRID_MAX_PAYLOAD.
HYBRID_BATCH_BYTES = 256

#: Largest |x|, |y| (m) and |θ| (rad) a pose may report; beyond it the pose is out of range.
HYBRID_POSE_BOUND = 1.0e6

#: Lockstep: seconds a tick waits for every live real robot's pose before marking the
#: missing ones stale. Real time: a pose older than this at a tick is stale.
HYBRID_TIMEOUT = 1.0

#: Consecutive stale ticks after which a real robot is lost (no longer waited for).
HYBRID_LOST_AFTER = 3

#: Seconds the bridge waits for every listed real robot to register before tick 0.
HYBRID_REGISTER_TIMEOUT = 20.0

#: Seconds between a robot's heartbeats on .../live, and the MQTT keep-alive of every client.
HYBRID_HEARTBEAT = 1.0
HYBRID_KEEPALIVE = 5

#: Rejected messages kept in the record's log (all are counted).
HYBRID_REJECT_LOG = 1000

#: Where a real robot with no pose yet (or ever) is parked: this far below the wall's lowest
#: point, out of every sensor's range, not moving.
HYBRID_PARK_DEPTH = 1.0e3

#: A record written to a file is streamed: at most this many (tick, robot) values of each
#: variable (and as many messages and events) are held in memory before a chunk is appended.
HYBRID_RECORD_CHUNK = 2 ** 16

#: Ticks whose clock time the bridge keeps to measure a late pose's latency (older: NaN).
HYBRID_CLOCKS_KEPT = 4096

# --- Chaos control (wallchaos.control) ---------------------------------------------------

#: Central finite-difference step of Newton's Jacobian on P(z) − z. Measured on the square at
#: Φ = 60π/64: the Jacobian agrees to 1e-8 for steps 1e-7 … 1e-5 (1e-4 straddles a switch).
CONTROL_FD_STEP = 1e-6

#: Step of the linearisation the gains are designed from (A = DP(z*) and w = ∂P/∂p, relative
#: to max(|p|, 1) for a parameter): a secant over the scale the control acts on, not the
#: tangent, because the fixed-step map has kinks O(Δt²Δω) wherever a switch of the sensed
#: point crosses a stage of the step. Measured on the square at Φ = 60π/64 (OGY on r, 1 %,
#: 100 starts, 500 crossings): tangent (1e-6) 17 % captured, secants 1e-3, 3e-3, 1e-2: 22, 20, 23 %.
CONTROL_SECANT_STEP = 3e-3

#: Newton on P(z) − z stops when max|P(z) − z| is at most this (y and θ), or after CONTROL_NEWTON_ITER steps.
CONTROL_FIXED_TOL = 1e-10
CONTROL_NEWTON_ITER = 60
#: Newton's longest step (max norm): undamped, candidates near a ghost ran off to where the robot sees nothing.
CONTROL_NEWTON_STEP = 0.2

#: The uncontrolled run whose close returns seed Newton: its length, the fraction of its
#: section dropped first, how many close returns are tried, the distance within which two
#: fixed points are one, and the radius within which section points count as visits of z*.
CONTROL_SEARCH_TIME = 10000.0
CONTROL_SEARCH_SKIP = 0.1
CONTROL_CANDIDATES = 8
CONTROL_DISTINCT = 1e-6
CONTROL_VISIT_RADIUS = 0.05

#: A gain design is refused as uncontrollable below this relative size (f_u·w, det[w, Aw]).
CONTROL_SINGULAR = 1e-10

#: Grid points per gain component of the delayed-feedback design's first search.
CONTROL_DELAYED_GRID = 41

#: A control experiment: forward crossings per start, random starts (0, y0, θ0) drawn
#: uniformly from these ranges, OGY's capture neighbourhood (max |z − z*| in y and θ), and
#: the capture rule: a start is captured at crossing c when every later section point is
#: within CONTROL_CAPTURE_TOL of z* and at least CONTROL_HOLD crossings follow c.
CONTROL_CROSSINGS = 1000
CONTROL_Y0_RANGE = (-5.0, -1.0)
CONTROL_THETA0_RANGE = (-0.7853981633974483, 0.7853981633974483)
CONTROL_RADIUS = 0.1
CONTROL_CAPTURE_TOL = 0.01
CONTROL_HOLD = 100

#: Continuous delayed feedback's gain K when none is given (ω's term K(σ(t − τ) − σ(t))).
CONTROL_CONTINUOUS_GAIN = 0.5

#: OGY's targeting (Shinbrot, Grebogi, Ott & Yorke 1990): outside the capture neighbourhood,
#: δ is chosen (|δ| ≤ δ_max) to put the orbit on z*'s stable direction this many crossings
#: ahead, from two probes of the exact dynamics. 0 is OGY alone. At most CONTROL_TARGETING_MAX.
#: Measured on the square at Φ = 60π/64 (r, 1 %, 100 starts, 500 crossings): 0 (OGY alone)
#: 21 % captured; 1 crossing ahead 99 % (median 71 crossings); 2: 98 % (101); 3: 76 % (186).
CONTROL_TARGETING = 1
CONTROL_TARGETING_MAX = 8

# --- the swarm's chaos (swarm.lyapunov, swarm.order, measures.swarm, paper.swarm_study) --------------

#: At each renormalisation of the swarm's exponent, a robot's part of the separation is kept
#: at least this fraction of d0 (its weight at least the square, 1e-6): robots out of each
#: other's range evolve apart, and a part that decayed into the rounding of the positions
#: could not grow back when that robot becomes the most unstable one.
SWARM_LYAP_FLOOR = 1e-3

#: The swarm record's and study's default swarm: robots, ring periods (density n/periods per
#: period), and the recording interval (steps) of the order parameters.
SWARM_STUDY_N = 16
SWARM_STUDY_PERIODS = 4
SWARM_STUDY_EVERY = 10
