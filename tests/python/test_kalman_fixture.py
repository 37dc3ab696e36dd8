"""The Kalman-gain fixture the Rust tests compare against is what SciPy says
today: regenerate it in memory and compare with the committed file."""
import json

import numpy as np

import make_kalman_fixture as gen


def test_committed_fixture_matches_scipy():
    committed = json.loads(gen.PATH.read_text())
    fresh = gen.fixture()
    assert committed["cases"].keys() == fresh["cases"].keys()
    for name, case in fresh["cases"].items():
        for key in ("P", "L", "M"):
            ours = np.array(committed["cases"][name][key])
            theirs = np.array(case[key])
            assert ours.shape == theirs.shape, (name, key)
            # Round-off in LAPACK depends on the CPU's kernels: an element
            # that nearly cancels (1e-11 beside 1e-6) is held to the
            # matrix's scale, the others to 1e-10 of themselves.
            atol = 1e-12 * np.abs(theirs).max()
            np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=atol, err_msg=f"{name}: {key}")


def test_fixture_solves_the_riccati_equation():
    for name, case in gen.fixture()["cases"].items():
        scale = np.abs(np.array(case["P"])).max()
        assert case["residual_norm"] < 1e-12 * scale, name
