"""The simulated sounder's error model: footprint geometry, noise, gross errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_model.sounder import SounderErrors, ping, shallowest_range


def test_flat_bottom_gives_the_depth_below_the_transducer():
    p = SounderErrors()
    r, e, n = shallowest_range(lambda e, n: 6.0 + 0.0 * np.asarray(e), 3.0, 4.0, 0.3, p)
    assert r == pytest.approx(5.7)
    assert (e, n) == (3.0, 4.0)  # the axis when nothing is shallower


def test_sloping_bottom_returns_the_shallowest_slant_range_up_slope():
    p = SounderErrors(beam_width_deg=8.0, rings=8, spokes=16)
    slope = 0.10  # 5.7 deg: steeper than the 4 deg half beam, the beam edge is nearest

    def seabed(e, n):
        return 6.0 + slope * np.asarray(e)

    h = 5.7
    r, e, _ = shallowest_range(seabed, 0.0, 0.0, 0.3, p)
    th, half = math.atan(slope), math.radians(4.0)
    assert r == pytest.approx(h * math.cos(th) / math.cos(th - half), rel=2e-3)
    assert e < 0  # up slope (shallower to the West)


def test_noise_and_gross_error_rates():
    p = SounderErrors(spike_rate=0.05, double_echo_rate=0.05, dropout_rate=0.05, beam_width_deg=0)
    rng = np.random.default_rng(1)
    noise = np.random.default_rng(2).standard_normal(20000)
    out = [ping(lambda e, n: 10.3, 0.0, 0.0, 0.3, p, w, rng) for w in noise]
    r = np.array([o[0] for o in out])
    what = np.array([o[1] for o in out])
    for ev in ("spike", "double_echo", "dropout"):
        assert np.mean(what == ev) == pytest.approx(0.05, abs=0.01), ev
    ok = what == "ok"
    assert np.std(r[ok]) == pytest.approx(math.hypot(0.03, 0.001 * 10.0), rel=0.05)
    assert np.all(np.isnan(r[what == "dropout"]))
    assert np.median(r[what == "double_echo"]) == pytest.approx(2 * 10.0 + 0.3, abs=0.02)
    dev = np.abs(r[what == "spike"] - 10.0)
    assert dev.min() >= 0.5 - 0.15 and dev.max() <= 3.0 + 0.15


@pytest.mark.parametrize("bad", [dict(spike_rate=1.5), dict(sigma_a=-1.0), dict(beam_width_deg=95.0),
                                 dict(spike_min=2.0, spike_max=1.0)])  # fmt: skip
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError):
        SounderErrors(**bad).validate()
