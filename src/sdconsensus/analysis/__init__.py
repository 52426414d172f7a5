"""What the certificates and bounds are used for.

Upper bounds and worst sampling sequences, the mode and network tables, scans along λ
and τ̄, sweeps, gain design, and the evidence behind the claims audit.
"""
