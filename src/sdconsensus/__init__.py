"""sdconsensus: certified decay rates of second-order consensus with sampled-data exchange."""

import os as _os

# The computations are many tiny matrices (2×2 modes, small conic programs): BLAS
# threads only contend with each other and with parallel jobs (two processes with
# default threading ran 4.7 times slower than with one thread each on 2 cores).  An
# explicit setting in the environment wins; this has effect only if numpy is not yet
# imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.2.0"
