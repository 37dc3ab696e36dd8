"""End-to-end peer of `bin/bench allan`: a warm Python session's
`pandas.read_csv` of one column and `allantools.oadev` at octave taus, the
work `testbed allan FILE --column C --rate R` does before its fit.

Usage: allantools_csv.py CSV COLUMN RATE_HZ ROWS
Writes CSV first (ROWS rows of `t_s,COLUMN`: t at RATE_HZ and white noise of
0.05 from numpy's default_rng(1), `%.17g`, as BENCHMARKS.md's command
does), imports and warms up once, then prints one JSON line with the
versions and the file's size. Each line "go" on stdin then times one round
(read + oadev) and answers one JSON line with its seconds and the round's
taus and deviations; end of input ends the session. The bench drives the
rounds, so that they interleave with its own.
"""

import json
import os
import sys
import time

import allantools
import numpy as np
import pandas as pd


def write_csv(path, column, rate, rows):
    y = np.random.default_rng(1).normal(0, 0.05, rows)
    data = np.column_stack([np.arange(rows) / rate, y])
    np.savetxt(path, data, delimiter=",", header=f"t_s,{column}", comments="", fmt="%.17g")


def one_round(path, column, rate):
    t0 = time.perf_counter()
    y = pd.read_csv(path, usecols=[column])[column].to_numpy()
    taus, adev, _err, _n = allantools.oadev(y, rate=rate, data_type="freq", taus="octave")
    return time.perf_counter() - t0, taus, adev


def main():
    path, column, rate, rows = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
    write_csv(path, column, rate, rows)
    one_round(path, column, rate)
    print(json.dumps({
        "pandas": pd.__version__,
        "allantools": allantools.__version__,
        "numpy": np.__version__,
        "bytes": os.path.getsize(path),
    }), flush=True)
    for line in sys.stdin:
        if line.strip() != "go":
            continue
        s, taus, adev = one_round(path, column, rate)
        print(json.dumps({"s": s, "taus_s": [float(t) for t in taus], "adev": [float(a) for a in adev]}), flush=True)


if __name__ == "__main__":
    main()
