"""`testbed allan` against allantools (issue #6): the overlapping Allan
deviation at octave taus must equal allantools.oadev(y, rate, data_type="freq",
taus="octave") within 1e-9 relative, read from a CSV through the CLI.

allantools is pinned in requirements.txt; the series are generated here with
a seeded numpy generator, so the check needs no stored fixture.
"""

import json

import allantools
import numpy as np
import pytest

from conftest import run_testbed


def series(n, seed, mean=0.0):
    """White noise, a random walk and a held (bias-instability-like) value,
    on top of `mean` (gravity on an accelerometer tests the mean removal)."""
    rng = np.random.default_rng(seed)
    white = rng.normal(0.0, 0.05, n)
    walk = np.cumsum(rng.normal(0.0, 1e-4, n))
    held = np.repeat(rng.normal(0.0, 2e-3, n // 500 + 1), 500)[:n]
    return mean + white + walk + held


def write_csv(path, y, rate, with_time=True):
    cols = [np.arange(len(y)) / rate, y] if with_time else [y]
    header = "t_s,rate" if with_time else "rate"
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.17g")


@pytest.mark.parametrize(
    "n, rate, mean, with_time",
    [
        (1_080_000, 100.0, 0.0, True),  # the benchmark's size: 3 h at 100 Hz
        (1_000, 10.0, 9.80665, True),  # a large mean, as gravity on an accelerometer
        (1_023, 50.0, -3.0, False),  # 2^10 − 1 samples: the last octave's edge; --rate
    ],
)
def test_oadev_equals_allantools(tmp_path, n, rate, mean, with_time):
    y = series(n, seed=n, mean=mean)
    csv = tmp_path / "series.csv"
    write_csv(csv, y, rate, with_time)
    args = ["allan", csv, "--column", "rate", "--json", "--out", tmp_path / "allan"]
    if not with_time:
        args += ["--rate", rate]
    ours = json.loads(run_testbed(*args))
    taus, adev, _err, _n = allantools.oadev(y, rate=rate, data_type="freq", taus="octave")
    assert len(ours["taus_s"]) == len(taus)
    np.testing.assert_allclose(ours["taus_s"], taus, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ours["adev"], adev, rtol=1e-9, atol=0)
    # Eq. 74 bars: adev / sqrt(2 (N/m − 1)).
    m = np.asarray(taus) * rate
    np.testing.assert_allclose(ours["adev_err"], adev / np.sqrt(2.0 * (n / m - 1.0)), rtol=1e-9)
    assert set(ours["params"]) == {
        "quantization", "white_noise", "bias_instability", "bias_instability_tau_s", "random_walk", "rate_ramp"
    }
    # The white noise here is 0.05 per sample at `rate`: 0.05/sqrt(rate) per sqrt(Hz).
    assert ours["params"]["white_noise"] == pytest.approx(0.05 / np.sqrt(rate), rel=0.05)
