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

#: Largest number of consecutive segments grouped into one culling block.
BLOCK_MAX_SEGMENTS = 8

#: A block is closed early when its bounding box diagonal would exceed this fraction of R.
BLOCK_MAX_EXTENT = 0.25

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

# --- Figures and their measures (wallchaos.analysis) -------------------------------------

#: Two section values closer than this (length for y, radians for θ) count as the same
#: value when counting distinct values and testing for a period. A settled periodic orbit
#: repeats its section values to about 1e-11 (RK4, Δt = 0.1); the narrowest aperiodic
#: channels seen span 1e-5 with a few hundred values, so neighbours lie 1e-7 apart.
DISTINCT_TOL = 1e-8

#: Longest period looked for: a run whose section values repeat with no period up to
#: this is reported as aperiodic (period 0).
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
