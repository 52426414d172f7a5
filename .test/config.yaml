# A small configuration that runs the whole workflow in about two minutes (the
# Snakemake catalog's convention): CI copies the workflow and runs it with this file
# as its config.yaml, beside the default config.yaml.
graphs: [paper, ring:5]
kp: [1.0]
kd: [2.0]
tau_bar: [1.0]
methods: [printed, derived, lifted, polar]
certify:
  tol: 1.0e-3
  polar_order: 4
bounds:
  search_length: 4
  search_starts: 4
sweeps:
  tiny:
    tau_bar: [0.5, 1.0]
    methods: [derived]
bracket:           # a small refinement budget: one low polar order, a short search, loose targets
  target: 0.05
  paper_point: 0.02
  max_order: 4
  paper_order: 4
  search_length: 4
  search_starts: 4
curves:
  lambda_points: 9
  tau_bars: {start: 0.25, stop: 1.25, num: 5}
  methods: [derived]
  search_length: 2
  search_starts: 2
evidence:
  runs: 2
  horizon: 20.0
asynchronous:
  graphs: [ring:5]   # five agents: the smallest certificate of the asynchronous protocol
  bracket_graphs: [ring:5]
  bracket_tau_bars: [1.0]
  bracket_h_min: [0.0, 0.2]
  search_budget: 40
  runs: 1
  laws: [uniform, staggered, fast]
  horizon: 30.0
  tol: 1.0e-2
design:
  variants: [full]
  methods: [derived]
  grid: [5, 5]
  tol: 1.0e-3
