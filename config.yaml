# sdconsensus configuration. Every key is optional (defaults and ranges live in
# workflow/schemas/config.schema.yaml); the values below reproduce the paper's example.

# Root seed of every random draw (initial conditions, sampling sequences).
seed: 20140601

# Graphs to certify: paper (the paper's 6-agent example), ring:N, path:N, star:N,
# complete:N, grid:RxC, or file:PATH (a CSV of 0/1 adjacency entries).
graphs: [paper]

# Gains and maximal sampling interval (s); every combination is certified.
kp: [1.0]
kd: [2.0]
tau_bar: [1.0]

# full: positions and velocities are sent (B); position: positions only (B'). The
# self-sampled protocol uses the agent's own sampled state too (modes y' = A0 y +
# (lambda - 1) K y(t_k)): self_sampled (positions and velocities), self_sampled_position.
variants: [full, position, self_sampled, self_sampled_position]
# printed: the LMI exactly as the paper prints it (no proof: computed and judged, never a
# result); derived: the LMI that follows from the paper's Lyapunov-Krasovskii functional
# (they differ in one sign); lifted: a quadratic function of the sampled state; polar: a
# non-quadratic function |y|^2 p(theta) of the sampled state. lifted and polar are found
# by a solver and then verified, without one, on every admissible interval.
methods: [printed, derived, lifted, polar]

# Smallest admissible sampling interval (s): 0 admits any interval in (0, tau_bar].
h_min: 0.0

certify:
  tol: 1.0e-4        # bisection tolerance on alpha (1/s)
  margin: 1.0e-7     # minimum LMI margin that counts as strictly feasible
  backend: clarabel  # clarabel (native, compiled once) or cvxpy (DPP through cvxpy)
  lifted_cells: 32   # grid h = tau_bar k/32 of the lifted search for P (verified on every h)
  polar_order: 8     # order K of the polar certificate's trigonometric polynomial

bounds:
  n_grid: 400            # constant sampling intervals h in (0, tau_bar] tried
  soundness_tol: 1.0e-6  # a certificate above the exact bound by more is unsound
  sequence_length: 3     # periodic sampling sequences of up to 3 intervals searched
  sequence_grid: 24      # grid points per interval in that search
  search_length: 8       # longer sequences mixing tau_bar-long intervals with bursts of
  search_starts: 12      #   short ones: local search from 12 seeded starts per length
  search_seed: 1

# Brackets [best valid certificate, best upper bound] on the true rate along the curves:
# where (upper - lower)/upper exceeds target, a longer sequence search and polar
# certificates of order 8, 16, ... up to max_order refine it (results/curves/brackets.csv
# says for each point whether the target was met or the budget spent; docs/methods.md).
bracket:
  target: 0.01       # relative width aimed for along the curves
  paper_point: 0.001 # and at the paper's operating point (the certificate tables)
  max_order: 8       # highest polar order tried (1..32): 16 narrows more points, slower
  paper_order: 32    # and at the paper's operating point
  search_length: 16  # the refinement's burst search (see bounds)
  search_starts: 24
  min_rate: 0.02     # 1/s: brackets whose upper bound lies below are not refined

# Named parameter sweeps: any of graphs, kp, kd, tau_bar, variants, methods and tol. A sweep
# INHERITS every key it omits from the top level above (graphs: [paper] here, so adding a
# graph at the top adds it to the tau and gains sweeps too; tol from certify.tol; h_min
# always). One job per (graph, variant, method, tau_bar, kp); results in
# results/sweeps/<name>.csv, figures results/figures/sweep_<name>_{tau,gains,size}.
# Random graph families carry their seed in the name, e.g. erdos_renyi:N:P:SEED.
sweeps:
  tau:          # certified rate against tau_bar
    tau_bar: [0.5, 1.0, 1.5]
    variants: [full]
    methods: [derived]
  gains:        # heat map over (kp, kd), 13 x 13, log-spaced through the paper's (1, 2)
    kp: {start: 0.25, stop: 4.0, num: 13, spacing: log}
    kd: {start: 0.5, stop: 8.0, num: 13, spacing: log}
    variants: [full]
    methods: [derived, lifted]
    tol: 1.0e-3
  size:         # certified rate against network size, per family, each at a fixed mean degree:
    # odd rings (degree 2; an even ring is bipartite, and derived certifies nothing at its
    # mode lambda = -1 with kp = 1, kd = 2, tau_bar = 1) and G(N, P) with P = 8/(N - 1),
    # an expected mean degree of 8 at every N
    graphs: [ring:3, ring:5, ring:7, ring:9, erdos_renyi:21:0.4:1, erdos_renyi:41:0.2:1,
             erdos_renyi:81:0.1:1, erdos_renyi:161:0.05:1, erdos_renyi:321:0.025:1]
    variants: [full]
    methods: [derived]

# Certified alpha against lambda in [-1, 0.95] (at tau_bar) and against tau_bar (for graph).
# A list of values may also be written as a range {start, stop, num, spacing: linear|log}.
curves:
  graph: paper
  kp: 1.0
  kd: 2.0
  tau_bar: 1.0
  lambda_points: 81
  tau_bars: {start: 0.05, stop: 2.05, num: 41}
  methods: [printed, derived, lifted]   # polar costs about 0.2 s a mode: add it if wanted
  search_length: 6   # the curves' bounds: a shorter burst search (see bounds)
  search_starts: 3
  tol: 1.0e-3        # search tolerance of the curves (figure resolution)

# The paper does not state its initial conditions, sampling law or horizon; these are ours.
simulation:
  graphs: [paper]
  kp: 1.0
  kd: 2.0
  tau_bar: 1.0
  horizon: 20.0      # s
  dense: 20          # output points per sampling interval
  sampling:
    law: uniform     # uniform on [low, high] or periodic at high
    low: 0.1         # s
    high: 1.0        # s (at most tau_bar)
  initial:
    x: [-5.0, 5.0]   # initial positions ~ U[x0, x1] (m)
    v: [-1.0, 1.0]   # initial velocities ~ U[v0, v1] (m/s)

# Monte Carlo evidence: seeded runs per sampling law for each simulated graph and variant,
# with the simulation's gains, tau_bar and uniform law.
evidence:
  runs: 4
  horizon: 60.0      # s

# Beyond the paper (its future work). Asynchronous exchange: each agent broadcasts at its own
# instants, intervals in (0, tau_bar] per agent (docs/asynchronous.md). Seeded runs of every
# per-agent law, the slowest periodic asynchronous schedule found, and a certificate for
# graphs of at most certify_max_agents agents. It runs on the simulated graphs unless a
# list is given here (graphs: [] turns it off).
asynchronous:
  variants: [full, position]
  kp: 1.0
  kd: 2.0
  tau_bar: 1.0       # s
  laws: [uniform, periodic, staggered, phases, mixed, fast]
  runs: 4
  horizon: 60.0      # s
  low: 0.1           # s: the uniform law's lower end and the fast agents' interval
  high: 1.0          # s
  tol: 1.0e-4        # bisection tolerance of the certificate (1/s)
  certify_max_agents: 8
  bound_starts: 4    # random starts of the slowest-schedule search
  search_budget: 150 # schedules each search evaluates (exact periodic products, ~1.2 ms each)
  search_h_floor: 0.01  # s: the shortest interval the search uses when h_min is below it
  # The full protocol's certificate with a minimum broadcast interval (docs/asynchronous.md
  # 3b), on the experiment's graphs at its tau_bar, for every bracket_h_min > 0.
  clocked_degree: 4  # even degree of the clock dependence
  clocked_pieces: 2  # pieces of [h_min, tau_bar]
  clocked_tol: 1.0e-3  # 1/s
  # The bracket table (upper sides on these graphs, any spec; certificates where the
  # experiment above computed them): every (tau_bar, h_min) with h_min <= tau_bar.
  bracket_graphs: [paper, path:6, star:6]
  bracket_tau_bars: [0.5, 1.0, 2.0]   # s
  bracket_h_min: [0.0, 0.05, 0.1, 0.2, 0.5]   # s: every interval in [h_min, tau_bar]

# Gain design: the (kp, kd) with the best valid certified network rate at tau_bar, by a
# 9 x 9 log-spaced grid and a local refinement, against the paper's (1, 2). It designs for
# the simulated graphs unless a list is given here (graphs: [] turns it off).
design:
  variants: [full, position]
  tau_bar: 1.0       # s
  methods: [derived, lifted]   # each mode takes the best of them
  kp_range: [0.1, 10.0]
  kd_range: [0.1, 10.0]
  grid: [9, 9]
  tol: 1.0e-4
  compare: [1.0, 2.0]
  widen: 1           # an optimum on the box's edge widens the box tenfold there, once
  polish: 24         # gain points of the polish on the tight rate (polar), about 1 s each

figures:
  width: 6.4   # in
  height: 5.2  # in
  dpi: 150
  font_size: 9

# The reproduced-bounds check (`snakemake -c2 check`) compares the tables with these.
check:
  expected_certificates: tests/expected/paper_certificates.csv
  expected_modes: tests/expected/paper_modes.csv
  atol: 5.0e-4
