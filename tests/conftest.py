import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import numba  # noqa: E402

# The test problems are small: one numba thread avoids thread wake-ups, which cost
# milliseconds per parallel region on a shared, loaded machine. The parallel code
# paths are exercised by tests/test_threads.py.
numba.set_num_threads(1)

import sph.pressure  # noqa: E402

# every pressure system the tests assemble is checked for rows with a non-negative diagonal
sph.pressure.CHECK_DIAGONALS = True
