"""Test-session setup: single-threaded BLAS/OpenMP before numpy and exudyn load (small dense solves)."""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
