"""Peer of `bin/bench allan`: allantools' overlapping Allan deviation at
octave taus, timed on the series the bench wrote.

Usage: allantools_oadev.py SERIES.f64 RATE_HZ ROUNDS
Reads little-endian float64 samples, runs
`allantools.oadev(y, rate=RATE_HZ, data_type="freq", taus="octave")`
ROUNDS times, and prints one JSON object: the best and median wall times and
the last result's taus and deviations (for the value check).
"""

import json
import statistics
import sys
import time

import allantools
import numpy as np


def main():
    path, rate, rounds = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
    y = np.fromfile(path, dtype="<f8")
    times = []
    for _ in range(max(rounds, 1)):
        t0 = time.perf_counter()
        taus, adev, _err, _n = allantools.oadev(y, rate=rate, data_type="freq", taus="octave")
        times.append(time.perf_counter() - t0)
    print(json.dumps({
        "allantools": allantools.__version__,
        "numpy": np.__version__,
        "best_s": min(times),
        "median_s": statistics.median(times),
        "taus_s": [float(t) for t in taus],
        "adev": [float(a) for a in adev],
    }))


if __name__ == "__main__":
    main()
