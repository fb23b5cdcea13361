// Every constant and bound the CPU reference and the shaders share: one table, compiled into both
// (kernel/dialect.glsl). Lengths relative to h are multiplied by h at the point of use.

// Neighbourhoods: the lattice radius is at most PSS_MAX_RADIUS voxels; a shader variant sizes its
// arrays for NB_RADIUS (a define; the C++ reference takes the largest).
KCONST int PSS_MAX_RADIUS = 4;
// Whether the Lanczos-3 crossings (crossing order 4) are compiled in: a define, so that the slice
// passes at orders 1-3 do not carry their code (1.5x their fragments' time on llvmpipe); the C++
// reference always has them and takes the order at run time.
#ifndef CROSSING_LANCZOS
#define CROSSING_LANCZOS 1
#endif
#ifndef NB_RADIUS
#define NB_RADIUS 4
#endif
KCONST int NB_SIDE = 2 * NB_RADIUS + 2;  // the smooth window of radius r + 1/2 spans 2 r + 2 voxels
KCONST int NB_MAX = NB_SIDE * NB_SIDE * NB_SIDE;

// Solvers.
KCONST int EIGEN_ITERATIONS = 8;            // inverse power iterations for the smallest eigenvector
KCONST real EIGEN_SHIFT = 1e-6;             // of the trace: keeps an exactly planar covariance invertible
KCONST real EIGEN_DETERMINANT_FLOOR = 1e-30;  // of trace^3: below it the matrix counts as singular
KCONST real TIKHONOV_SHIFT = 1e-6;          // of the mean diagonal, added to every normal-equation solve
KCONST real SINGULAR_PIVOT = 1e-5;          // of the mean diagonal: a pivot this small was lost to cancellation
KCONST int BRENT_MAX_ITERATIONS = 20;       // per minimisation of eq. 4: at most 21 energy evaluations
KCONST real BRENT_ZEPS = 1e-12;             // Numerical Recipes' guard against a zero tolerance
KCONST real BRENT_TOLERANCE = 2e-4;         // of h, absolute in t; float resolves eq. 4's minimum to about 1e-4 h over a 9^3 box, and tighter made the GPU's searches run longer than the CPU's
KCONST real RAY_QUADRATIC_DEGENERACY = 1e-6;  // |a2| <= this |a1|: the ray meets the polynomial linearly

// Work. One ray step runs at most LOOP_BUDGET loop iterations, counted alike on both backends
// (each level of a nested loop, and a fixed cost for the solvers' small loops), and ends with
// STATUS_BUDGET when they run out: a bound on a fragment's time, and below the 65535 iterations
// after which llvmpipe silently ends all loops of a shader invocation (README, GL facts; a vector
// of fragments that diverge can still reach that limit together).
KCONST int LOOP_BUDGET = 60000;
KCONST int SOLVE4_WORK = 64;       // the loop iterations of one solveSymmetric4, rounded up
KCONST int EIGENVECTOR_WORK = 8;   // EIGEN_ITERATIONS

// Fits.
KCONST real WEIGHT_FLOOR = 1e-12;           // total weight below it: no neighbours worth fitting
KCONST real ZERO_GRADIENT = 1e-9;           // of max |grad f|: no initial normal
KCONST real CROSSING_FACING = 0.25;         // cosine from which a crossing's gradient fully faces the normal; its weight falls to 0 at 90 degrees
KCONST real CROSSING_CURVATURE_CAP = 0.9;   // of |f1 - f0|: the most curvature a crossing's quadratic may take (it stays monotone on the edge)
KCONST real PROFILE_MIN_STEP = 1e-3;        // of the edge's step: the least its neighbour intervals' steps may be for a blurred-step crossing
KCONST real PROFILE_MAX_CENTRE = 2.0;       // voxels: how far from the edge's middle the blurred step's centre may lie (the six values span 2.5 on each side)
KCONST real PROFILE_MIN_BLUR = 0.2;         // voxels: the sharpest blur the four samples resolve
KCONST real PROFILE_MAX_RESIDUAL = 0.2;     // of the step's height: how far the values two voxels out may lie from a blurred step's
KCONST real LANCZOS_FLAT = 0.02;            // of a spike's step: how far its neighbours may differ from the values beyond them for it to rise from flat ground (a binary volume's voxel)
KCONST real LANCZOS_MIN_BEND = 0.01;        // of the edge's step: the least second difference among the six values for the Lanczos-3 crossing (below, a line: a plane, a distance field of radius over 100 voxels)
KCONST real PROFILE_MAX_MOVE = 0.25;        // voxels: how far from the quadratic's crossing a blurred-step crossing may move
KCONST real SETTLE_TOLERANCE = 1e-3;        // of h: the predictor and corrector iterations stop when t moves less
KCONST real GUARD_GRADIENT_FRACTION = 0.5;  // gradient surfaces: the hit needs half the threshold

// Fit statuses (Ponca's), the same on both backends.
KCONST int FIT_OK = 0;
KCONST int FIT_TOO_FEW = 1;           // total weight under WEIGHT_FLOOR or fewer points than unknowns
KCONST int FIT_SINGULAR = 2;          // a pivot vanished: the regularised solution is used
KCONST int FIT_NO_CONVERGENCE = 3;    // an iteration ran out of its bound
KCONST int FIT_NEED_ANOTHER_PASS = 4; // an iterated fit has not settled yet

// Outcomes of one projection or ray step (core/pss.h PssStatus has the same values).
KCONST int STATUS_HIT = 0;
KCONST int STATUS_ZERO_GRADIENT = 1;
KCONST int STATUS_NO_WEIGHT = 2;
KCONST int STATUS_LEFT_BALL = 3;
KCONST int STATUS_NO_INTERSECTION = 4;
KCONST int STATUS_GUARD_REJECTED = 5;
KCONST int STATUS_EXHAUSTED = 6;
KCONST int STATUS_BUDGET = 7;          // the ray step ran out of LOOP_BUDGET
KCONST int STATUS_COUNT = 8;

// What a ray step noticed on the way, whatever its outcome (bits, counted in the report).
KCONST int EVENT_POLYNOMIAL_SINGULAR = 1;  // a height-quadric system lost a pivot
KCONST int EVENT_PREDICTOR_UNSETTLED = 2;  // the predictor's t / normal iteration hit its bound
KCONST int EVENT_CORRECTOR_UNSETTLED = 4;  // the corrector's inner iteration hit its bound
KCONST int EVENT_BRENT_UNCONVERGED = 8;    // a Brent minimisation hit BRENT_MAX_ITERATIONS
KCONST int EVENT_COUNT = 4;

// What one pass over a lattice neighbourhood feeds (bits; constant at every call site, so the
// compiler keeps only the work asked for).
KCONST int GATHER_PLANE = 1;    // the weighted plane / covariance fit
KCONST int GATHER_QUADRIC = 2;  // the height quadric
KCONST int GATHER_STORE = 4;    // the neighbour arrays (the corrector evaluates eq. 4 many times)

// The cell scheme (not in paper 001; share/shaders/kernel/cell_surface.glsl): the surface drawn is
// the blend of the PSS fits of the surface-crossing cells, found by Newton along the ray from its
// first trilinear crossing.
KCONST int CELL_BRICK = 8;                 // cells per side of a brick of the fit table
KCONST int CELL_NEWTON_ITERATIONS = 8;     // bound on the Newton steps along one ray
KCONST real CELL_WEIGHT_FLOOR = 0.05;      // blend weight of the fitted corners below it: no surface here
KCONST real CELL_MIN_SLOPE = 0.02;         // |<grad F, d>| below this |grad F|: the ray grazes the blend
KCONST real CELL_TOLERANCE = 1e-4;         // of h: Newton stops when the step is smaller
KCONST real CELL_MAX_ALONG = 8.0;          // of the largest shift across the surface: the largest along the ray
KCONST int CELL_SEED_ATTEMPTS = 4;         // trilinear crossings along one ray that may seed Newton
KCONST real CELL_SCAN_STEP = 0.25;         // of the largest shift: the scan's sample spacing where Newton fails
KCONST int CELL_SCAN_STEPS = 64;           // bound on the scan's samples
KCONST int CELL_SCAN_BISECTIONS = 16;      // bisections of a sign change the scan found
KCONST real CELL_GRAZE = 0.25;            // of the largest shift: a ray passing the blend this close without crossing is drawn at its closest approach
KCONST real CELL_SILHOUETTE_REACH = 1.0;  // of the largest shift: how far along the ray from its sample nearest the iso-value a silhouette ray looks for the fits' surface
KCONST real CELL_SCAN_RESIDUAL = 0.05;     // of the largest shift: |F| at a scan's zero above it is a jump of the blend, not a surface
KCONST int CELL_HIT = 0;                   // outcomes of cellSurfaceHit
KCONST int CELL_NO_FITS = 1;
KCONST int CELL_FAILED = 2;

// The PSS of a point cloud (paper 001, section 5.2; share/shaders/kernel/point_pss.glsl). Lengths
// are in units of the smoothing length h.
KCONST real POINT_NEIGHBOUR_RADIUS = 2.0;  // of h: the range query around a fit's point (the paper's 2h)
KCONST int POINT_MIN_NEIGHBOURS = 6;       // fewer in range: no fit there
KCONST int POINT_STORED = 128;             // neighbours a fit keeps from its first walk for the second
KCONST int POINT_LAYERS = 3;               // balls a ray projects from, front to back, before it counts as missed
KCONST int POINT_RIM_SKIPS = 12;           // balls behind a failed one passed over for missing their own quadric
KCONST real POINT_EPSILON = 1e-3;          // of h: a projection moving the point less has converged
KCONST real POINT_GRAZING = 1e-4;          // |<d, n>| below it: a ray along a tangent plane meets it at its closest approach
KCONST real POINT_BALL_SLACK = 2.0;        // of b: how far from the first ball's centre the iterations may go
KCONST real POINT_SECONDARY_OFFSET = 2.0;  // of b: how far off the surface a shadow or mirror ray starts
KCONST int POINT_LOOP_BUDGET = 60000;      // loop iterations per ray (llvmpipe ends shaders at 65535)
KCONST int POINT_HIT = 0;                  // outcomes of pointSurfaceHit: converged within epsilon
KCONST int POINT_UNSETTLED = 1;            // drawn at the last iteration's intersection, not yet within epsilon
KCONST int POINT_INITIAL = 2;              // the projection left the first ball (the paper kills it) or found too
                                           // few neighbours: drawn at the first intersection
KCONST int POINT_MISSED = 3;               // no point's quadric meets the ray inside its ball
KCONST int POINT_BUDGET = 4;               // the ray ran out of POINT_LOOP_BUDGET
KCONST int POINT_STATUS_COUNT = 5;
