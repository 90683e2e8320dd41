"""Robot1's planners (VI, EM), robot2's hidden policies, the loops and sweeps."""

import os as _os

# Our linear algebra is small dense matrices; OpenBLAS threads only add contention
# there (a ch2 fit took 16x longer with 2 threads on a busy 2-core machine).
# Set before numpy loads; an explicit setting by the user wins.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
