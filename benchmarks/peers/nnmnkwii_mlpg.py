"""Peer side of benchmarks/mlpg_speed.py, run inside the nnmnkwii venv: times nnmnkwii's mlpg on
the same inputs and prints JSON."""

import json
import sys
import time

import numpy as np
from nnmnkwii.paramgen import mlpg

means, variances = np.load(sys.argv[1]), np.load(sys.argv[2])
repeats = int(sys.argv[3])
windows = [(0, 0, np.array([1.0])), (1, 1, np.array([-0.5, 0.0, 0.5]))]
out = mlpg(means, variances, windows)
start = time.perf_counter()
for _ in range(repeats):
    mlpg(means, variances, windows)
elapsed = (time.perf_counter() - start) / repeats
np.save(sys.argv[4], out)
print(json.dumps({"seconds": elapsed}))
