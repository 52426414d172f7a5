$schema: "http://json-schema.org/draft-07/schema#"
title: sdconsensus configuration
description: >
  Configuration of the replication pipeline. Every key has a default; see
  config.yaml for the values used to reproduce the paper and what each one means.
type: object
additionalProperties: false
definitions:
  positive_values:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}
  positive_range:
    description: >
      num values from start to stop (both included), evenly spaced (spacing linear) or
      evenly spaced in log scale (spacing log); expanded to a list before any job runs.
    type: object
    additionalProperties: false
    required: [start, stop, num]
    properties:
      start: {type: number, exclusiveMinimum: 0}
      stop: {type: number, exclusiveMinimum: 0}
      num: {type: integer, minimum: 1, maximum: 10000}
      spacing: {enum: [linear, log], default: linear}
  positive_list:
    description: A list of values > 0, or a range {start, stop, num, spacing}.
    oneOf:
      - $ref: "#/definitions/positive_values"
      - $ref: "#/definitions/positive_range"
properties:
  seed:
    description: Root seed of every random draw (initial conditions, sampling sequences).
    type: integer
    x-domain: seed
  graphs:
    description: >
      Graphs to certify: paper, ring:N, path:N, star:N, complete:N, grid:RxC, file:PATH
      (a 0/1 adjacency CSV), erdos_renyi:N:P:SEED, geometric:N:R:SEED,
      barabasi_albert:N:M:SEED, watts_strogatz:N:K:P:SEED.
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, minLength: 1}
    default: [paper]
  kp:
    description: Proportional gains k_p to certify.
    $ref: "#/definitions/positive_list"
    x-domain: gain
    default: [1.0]
  kd:
    description: Derivative gains k_d to certify.
    $ref: "#/definitions/positive_list"
    x-domain: gain
    default: [2.0]
  tau_bar:
    description: Maximal sampling intervals tau_bar (s) to certify.
    $ref: "#/definitions/positive_list"
    x-domain: tau_bar
    default: [1.0]
  variants:
    description: >-
      Protocol variants (full sends positions and velocities, position sends positions only;
      self_sampled and self_sampled_position are the same with the agent's own state sampled
      too, instead of used continuously).
    type: array
    minItems: 1
    uniqueItems: true
    items: {x-enum: variants}
    default: [full, position, self_sampled, self_sampled_position]
  methods:
    description: >
      Certificates: printed (the paper's LMI as printed; no proof, judged only),
      derived (the LMI that follows from its functional), lifted (a quadratic function
      of the sampled state, verified on every interval), polar (a homogeneous function
      |y|^2 p(theta) of a 2-dimensional mode, verified on every interval).
    type: array
    minItems: 1
    uniqueItems: true
    items: {x-enum: methods}
    default: [printed, derived, lifted, polar]
  h_min:
    description: >
      Smallest admissible sampling interval (s), 0 <= h_min < every tau_bar: certificates,
      bounds and worst sequences consider intervals in [h_min, tau_bar] only (0: any
      interval in (0, tau_bar]).
    type: number
    x-domain: h_min
  certify:
    type: object
    additionalProperties: false
    default: {}
    properties:
      tol:
        description: Bisection tolerance on alpha (1/s).
        type: number
        x-domain: tol
      margin:
        description: Minimum LMI margin t that counts as strictly feasible.
        type: number
        x-domain: margin
      backend:
        description: clarabel (native, fast) or cvxpy (DPP model through cvxpy).
        x-enum: backends
      lifted_cells:
        description: >
          Uniform grid points h = tau_bar k/lifted_cells at which the lifted certificate's
          search for P imposes its condition (the verification of P covers every h).
        type: integer
        x-domain: cells
      polar_order:
        description: Order K of the polar certificate's trigonometric polynomial (1 = quadratic).
        type: integer
        x-domain: order
  bracket:
    type: object
    additionalProperties: false
    default: {}
    properties:
      target:
        description: >
          Relative width (upper - lower)/upper to which every bracket of the curves and
          sweeps is refined (on the modes that can bind: a polar certificate, a longer
          sequence search where it alone falls short, then polar of rising order);
          points the budget cannot bring there are marked refined = budget.
        type: number
        x-domain: bracket_target
      paper_point:
        description: The same target at the paper's operating point (the certificate tables).
        type: number
        x-domain: bracket_target
      max_order:
        description: Highest order of the polar certificate the refinement tries.
        type: integer
        x-domain: order
      paper_order:
        description: >
          Highest order of the polar certificate the refinement tries at the paper's
          operating point (the certificate tables).
        type: integer
        x-domain: order
      search_length:
        description: Longest sequence of the refinement's burst search.
        type: integer
        x-domain: search_length
      search_starts:
        description: Seeded starts per length of the refinement's burst search.
        type: integer
        x-domain: search_starts
      min_rate:
        description: >
          Brackets whose upper bound lies below this rate (1/s) are not refined
          (refined = floor): near zero a relative width says little.
        type: number
        x-domain: alpha
  bounds:
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_grid:
        description: Grid points h in (0, tau_bar] for the constant-sampling bound.
        type: integer
        x-domain: n_grid
      soundness_tol:
        description: A certificate above its mode's best upper bound by more than this is inconsistent (1/s).
        type: number
        x-domain: soundness_tol
      sequence_length:
        description: Longest periodic sampling sequence searched for a sharper bound (1 = constant only).
        type: integer
        x-domain: sequence_length
      sequence_grid:
        description: Grid points per interval in the periodic-sequence search.
        type: integer
        x-domain: sequence_grid
      search_length:
        description: >
          Longest sequence of long intervals and bursts of short ones in the local
          search for slower sampling (0 turns the search off).
        type: integer
        x-domain: search_length
      search_starts:
        description: Seeded starts of that search per sequence length.
        type: integer
        x-domain: search_starts
      search_seed:
        description: Seed of the search's random starts (independent of the simulations' seed).
        type: integer
        x-domain: seed
  sweeps:
    description: >
      Named parameter sweeps. Each lists any of graphs, kp, kd, tau_bar, variants and
      methods (omitted keys take the top-level values), and tol (the search tolerance
      on alpha, default certify.tol); every combination is certified and its bracket
      refined (bracket), in one job per (graph, variant, tau_bar, kp) holding every kd
      and method.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        graphs:
          description: Graphs of this sweep (default the top-level graphs).
          type: array
          minItems: 1
          uniqueItems: true
          items: {type: string, minLength: 1}
        kp: {description: "Proportional gains of this sweep (default the top-level kp).", $ref: "#/definitions/positive_list", x-domain: gain}
        kd: {description: "Derivative gains of this sweep (default the top-level kd).", $ref: "#/definitions/positive_list", x-domain: gain}
        tau_bar: {description: "Maximal sampling intervals (s) of this sweep (default the top-level tau_bar).", $ref: "#/definitions/positive_list", x-domain: tau_bar}
        variants:
          description: Protocol variants of this sweep (default the top-level variants).
          type: array
          minItems: 1
          uniqueItems: true
          items: {x-enum: variants}
        methods:
          description: Methods of this sweep (default the top-level methods).
          type: array
          minItems: 1
          uniqueItems: true
          items: {x-enum: methods}
        tol:
          description: Search tolerance on alpha (1/s) of this sweep (default certify.tol).
          type: number
          x-domain: tol
  curves:
    description: Certified alpha against the mode eigenvalue and against tau_bar, for one graph and gains.
    type: object
    additionalProperties: false
    default: {}
    properties:
      graph:
        description: Graph of the alpha-versus-tau_bar curve (must be listed in graphs).
        type: string
        default: paper
      kp: {description: "Proportional gain k_p of the curves.", type: number, x-domain: gain, default: 1.0}
      kd: {description: "Derivative gain k_d of the curves.", type: number, x-domain: gain, default: 2.0}
      tau_bar:
        description: tau_bar (s) of the alpha-versus-lambda curve.
        type: number
        x-domain: tau_bar
        default: 1.0
      lambda_points:
        description: Points of the lambda grid on [-1, 0.95].
        type: integer
        minimum: 2
        maximum: 400
        default: 81
      tau_bars:
        description: tau_bar values (s) of the alpha-versus-tau_bar curve.
        $ref: "#/definitions/positive_list"
        x-domain: tau_bar
        default: {start: 0.05, stop: 2.05, num: 41}
      methods:
        description: >
          Methods drawn in the curves (polar is left out by default: it costs about 0.2 s
          a mode, and the curves certify several hundred modes; the refinement adds it
          where a bracket is too wide).
        type: array
        minItems: 1
        uniqueItems: true
        items: {x-enum: methods}
        default: [printed, derived, lifted]
      search_length:
        description: Longest burst sequence searched for the curves' bounds (0 off).
        type: integer
        x-domain: search_length
        default: 6
      search_starts:
        description: Seeded starts of that search per sequence length, for the curves.
        type: integer
        x-domain: search_starts
        default: 3
      tol:
        description: Bisection tolerance on alpha for the curves (1/s), coarser than certify.tol.
        type: number
        x-domain: tol
        default: 1.0e-3
  simulation:
    type: object
    additionalProperties: false
    default: {}
    properties:
      graphs:
        description: Graphs to simulate (each must also be listed in graphs).
        type: array
        uniqueItems: true
        items: {type: string, minLength: 1}
        default: [paper]
      kp: {description: "Proportional gain k_p of the simulations.", type: number, x-domain: gain}
      kd: {description: "Derivative gain k_d of the simulations.", type: number, x-domain: gain}
      tau_bar: {description: "Maximal sampling interval (s) of the simulations.", type: number, x-domain: tau_bar}
      horizon:
        description: Simulated time (s).
        type: number
        x-domain: horizon
      dense:
        description: Output points per sampling interval for the plots.
        type: integer
        x-domain: dense
      sampling:
        type: object
        additionalProperties: false
        default: {}
        properties:
          law:
            description: uniform on [low, high], or periodic at high.
            x-enum: sampling_laws
          low:
            description: Smallest interval (s), low <= high. Default tau_bar/10.
            type: number
            x-domain: interval
          high:
            description: Largest interval (s), high <= tau_bar. Default tau_bar.
            type: number
            x-domain: interval
      initial:
        type: object
        additionalProperties: false
        default: {}
        properties:
          x:
            description: Initial positions drawn uniformly from [x[0], x[1]] (m).
            type: array
            items: {type: number}
            x-domain: state
            minItems: 2
            maxItems: 2
          v:
            description: Initial velocities drawn uniformly from [v[0], v[1]] (m/s).
            type: array
            items: {type: number}
            x-domain: state
            minItems: 2
            maxItems: 2
  evidence:
    description: Monte Carlo decay runs per simulated graph and variant.
    type: object
    additionalProperties: false
    default: {}
    properties:
      runs:
        description: Seeded runs per sampling law (uniform, periodic tau_bar, worst sequence).
        type: integer
        x-domain: runs
      horizon:
        description: Simulated time of each run (s).
        type: number
        x-domain: horizon
  asynchronous:
    description: >-
      Asynchronous exchange: every agent broadcasts at its own instants, intervals in
      (0, tau_bar] per agent and independent across agents (docs/asynchronous.md). Per
      graph and variant: seeded Monte Carlo runs of each law, the slowest periodic
      asynchronous schedule found, and a Lyapunov-Krasovskii certificate for small graphs.
      An empty graphs list turns it off.
    type: object
    additionalProperties: false
    default: {}
    properties:
      graphs:
        description: >-
          Graphs to run (each must be listed in graphs); null (the default) runs the
          simulated graphs (simulation.graphs).
        type: [array, "null"]
        uniqueItems: true
        items: {type: string}
        default: null
      variants:
        description: The paper's protocol variants (the asynchronous model has no self-sampled form).
        type: array
        uniqueItems: true
        items: {x-enum: async_variants}
        default: [full, position]
      kp:
        description: Proportional gain.
        type: number
        x-domain: gain
      kd:
        description: Derivative gain.
        type: number
        x-domain: gain
      tau_bar:
        description: Largest broadcast interval of every agent (s).
        type: number
        x-domain: tau_bar
      laws:
        description: >-
          Per-agent laws: uniform (i.i.d. on [low, high]), periodic (all at high, in phase:
          the synchronous protocol), staggered (all at high, phases spread evenly), phases
          (all at high, random phases), mixed (even agents at low, odd at high), fast (all at
          low, staggered).
        type: array
        minItems: 1
        uniqueItems: true
        items: {x-enum: async_laws}
      runs:
        description: Seeded runs per law.
        type: integer
        x-domain: runs
      horizon:
        description: Simulated time of each run (s).
        type: number
        x-domain: horizon
      low:
        description: Shortest interval of the uniform, mixed and fast laws (s), at most high.
        type: number
        x-domain: interval
      high:
        description: Longest interval of the laws (s), at most tau_bar.
        type: number
        x-domain: interval
      tol:
        description: Bisection tolerance of the asynchronous certificate (1/s).
        type: number
        x-domain: tol
      certify_max_agents:
        description: >-
          The certificate is attempted for graphs of at most this many agents (its LMI
          grows with the agents; 0 turns it off).
        type: integer
        x-domain: async_certify_agents
      bound_starts:
        description: Random starts of the search for a slow periodic asynchronous schedule.
        type: integer
        x-domain: bound_starts
      search_budget:
        description: >-
          Schedules one slowest-schedule search evaluates at most (each an exact periodic
          product, about 1.2 ms on six agents).
        type: integer
        x-domain: async_budget
      clocked_degree:
        description: >-
          Even degree of the polynomial clock dependence of the full protocol's certificate
          with a minimum broadcast interval (docs/asynchronous.md 3b); each step of 2 makes
          its sums of squares one block larger.
        type: integer
        x-domain: clocked_degree
      clocked_pieces:
        description: >-
          Pieces of [h_min, tau_bar] (geometric) in that certificate's clock dependence,
          besides [0, h_min].
        type: integer
        x-domain: clocked_pieces
      clocked_tol:
        description: Bisection tolerance of that certificate (1/s); each solve takes about 6 s on six agents.
        type: number
        x-domain: tol
      search_h_floor:
        description: >-
          Shortest broadcast interval the slowest-schedule search uses when h_min is below
          it (s), at most tau_bar; with h_min = 0 the full protocol's rate falls like
          k_p h / 2 with the interval h, so this sets how small its upper side gets.
        type: number
        x-domain: interval
      bracket_graphs:
        description: >-
          Graphs of the asynchronous bracket table (upper sides; any graph spec, not only
          those listed in graphs; an empty list leaves the table empty).
        type: array
        uniqueItems: true
        items: {type: string}
        default: [paper, path:6, star:6]
      bracket_tau_bars:
        description: Longest broadcast intervals of the bracket table (s).
        type: array
        uniqueItems: true
        items: {type: number}
        x-domain: tau_bar
      bracket_h_min:
        description: >-
          Minimum broadcast intervals of the bracket table (s); each (tau_bar, h_min) with
          h_min <= tau_bar is a row, and each must be at most the largest tau_bar.
        type: array
        uniqueItems: true
        items: {type: number}
        x-domain: h_min
  design:
    description: >-
      Gain design: for each listed graph and variant, the (kp, kd) that maximise the best
      valid certified network rate at tau_bar, by a coarse log-spaced grid and a local
      refinement, with the certificate, its exact bound and the comparison gains. An empty
      graphs list turns it off.
    type: object
    additionalProperties: false
    default: {}
    properties:
      graphs:
        description: >-
          Graphs to design for (each must be listed in graphs); null (the default) designs
          for the simulated graphs (simulation.graphs).
        type: [array, "null"]
        uniqueItems: true
        items: {type: string}
        default: null
      variants:
        description: Protocol variants to design for.
        type: array
        uniqueItems: true
        items: {x-enum: variants}
        default: [full, position]
      tau_bar:
        description: Maximal sampling interval (s).
        type: number
        x-domain: tau_bar
      methods:
        description: Valid methods; each mode takes the best of them.
        type: array
        minItems: 1
        uniqueItems: true
        items: {x-enum: valid_methods}
      kp_range:
        description: Search box of kp, [low, high] (log-spaced grid).
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number}
        x-domain: gain
      kd_range:
        description: Search box of kd, [low, high].
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number}
        x-domain: gain
      grid:
        description: Coarse grid points in kp and kd.
        type: array
        minItems: 2
        maxItems: 2
        items: {type: integer, minimum: 2, maximum: 50}
      tol:
        description: Bisection tolerance of every certified rate (1/s).
        type: number
        x-domain: tol
        default: 1.0e-4
      compare:
        description: Gains (kp, kd) to compare with (default the paper's).
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number}
        x-domain: gain
      widen:
        description: >
          Times an optimum on the box's edge widens the box tenfold on that side (within
          the gains' domain) and the refinement continues from it (0: never).
        type: integer
        x-domain: design_widen
      polish:
        description: >
          Gain points of the final polish, a Nelder-Mead run on the tight rate (the best
          valid certificate, polar included) from the better of the designed and the
          compared gains; it runs where the cheap certificates may have misled the search
          (0: never).
        type: integer
        x-domain: design_polish
  figures:
    type: object
    additionalProperties: false
    default: {}
    properties:
      width: {description: Figure width (in).,  type: number, exclusiveMinimum: 0, maximum: 40, default: 6.4}
      height: {description: Figure height (in)., type: number, exclusiveMinimum: 0, maximum: 40, default: 5.2}
      dpi: {description: PNG resolution., type: integer, minimum: 30, maximum: 1200, default: 150}
      font_size: {description: Font size (pt)., type: number, exclusiveMinimum: 0, maximum: 40, default: 9}
  check:
    type: object
    additionalProperties: false
    default: {}
    properties:
      expected_certificates:
        description: CSV of expected network certificates and bounds (the reproduced-bounds check).
        type: string
        default: tests/expected/paper_certificates.csv
      expected_modes:
        description: CSV of expected per-mode certificates and bounds.
        type: string
        default: tests/expected/paper_modes.csv
      atol:
        description: Absolute tolerance of the check on alpha and upper_bound (1/s); an expected
          row with a value in its atol column is judged by that instead (in the default
          expectations the two lambda = 0 lifted rows, certified where the solver's margin
          meets its threshold, 0.002).
        type: number
        x-domain: check_atol
        default: 5.0e-4
