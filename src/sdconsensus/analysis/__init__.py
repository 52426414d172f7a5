"""What the certificates and bounds are used for.

``bounds`` (exact rates of admissible sampling sequences, the upper side of every
bracket; no solver), ``mode_tables`` (modes × gains × τ̄ tables, network rates and
consistency), ``scans`` (α against λ and τ̄), ``sweeps``, ``network_rate`` and ``design``
(gain design), ``decay`` (Monte Carlo decay fits), ``consensus`` (the consensus value and
Lemma 1's checks) and ``claims`` (the audit of the paper's claims).
"""
