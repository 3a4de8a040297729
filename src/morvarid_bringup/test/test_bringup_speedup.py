"""The launcher's speed-up meter (pure): reached speed-up, one warning per slow spell."""

from morvarid_bringup.speedup import SpeedupMeter


def test_reached_speedup_and_one_warning_per_slow_spell():
    m = SpeedupMeter(8.0, window=10.0)
    warnings = []
    for k in range(30):  # 3.9x for 30 s
        m.add(float(k), 3.9 * k)
        w = m.warning()
        if w:
            warnings.append(w)
    assert abs(m.achieved - 3.9) < 1e-9
    assert len(warnings) == 1 and "3.9x, below the 8x asked" in warnings[0]
    assert m.label() == "x 3.9 of 8x"
    t0 = 3.9 * 29
    for k in range(30, 60):  # recovers to 8x
        m.add(float(k), t0 + 8.0 * (k - 29))
        assert m.warning() is None
    for k in range(60, 90):  # slow again: warned again
        m.add(float(k), t0 + 8.0 * 31 + 2.0 * (k - 60))
        if m.warning():
            warnings.append(k)
    assert len(warnings) == 2


def test_as_fast_as_possible_never_warns():
    m = SpeedupMeter(0.0)
    for k in range(30):
        m.add(float(k), 5.0 * k)
        assert m.warning() is None
    assert m.label() == "x 5.0 of max"
