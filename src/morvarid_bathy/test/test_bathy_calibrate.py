"""Draft error of one transducer recovered from the three beams (simulated survey)."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_bathy import calibrate, georef, pipeline, synthetic, vessel


def test_a_5_cm_draft_error_is_recovered_within_1_cm_with_its_uncertainty():
    v = vessel.load(vessel.default_path())

    def sloped(x, y):  # 3 % across the lines: cancels between reciprocal lines
        return 6.0 + 0.03 * np.asarray(y) + 0.0 * np.asarray(x)

    data, _ = synthetic.SyntheticSurvey(seabed=sloped, lines=4, draft_bias={"port": 0.05},
                                        seed=6).make(v)  # fmt: skip
    s = pipeline.process(data, v, georef.Geodesy(36.856451, 53.369))
    ys = [t.lever_arm[1] for t in v.transducers]
    cal = calibrate.draft_errors(s, ys)
    port = cal["port"]
    print(f"draft correction port {100 * port['draft_correction_m']:.2f} +- "
          f"{100 * port['sigma_m']:.2f} cm (injected 5 cm)")  # fmt: skip
    assert port["draft_correction_m"] == pytest.approx(0.05, abs=0.01)
    assert 0 < port["sigma_m"] < 0.01
    assert abs(port["draft_correction_m"] - 0.05) < 3 * port["sigma_m"] + 0.003
    for name in ("center", "stbd"):
        assert abs(cal[name]["draft_correction_m"]) < 0.01


def test_a_150_ms_latency_is_recovered_within_20_ms_from_reciprocal_lines():
    v = vessel.load(vessel.default_path())

    def along_slope(x, y):  # a patch-test slope: 10 % along the lines
        return 6.0 + 0.10 * np.asarray(x) + 0.0 * np.asarray(y)

    # the same line run six times, both ways (on a 5 % slope and four runs this
    # estimate was 37 ms off: the method needs a steep slope)
    survey = synthetic.SyntheticSurvey(seabed=along_slope, lines=6, line_spacing=0.0,
                                       latency={n: 0.15 for n in v.names}, seed=7,
                                       position_sigma=0.05)  # fmt: skip
    data, _ = survey.make(v)
    s = pipeline.process(data, v, georef.Geodesy(36.856451, 53.369))
    cal = calibrate.latency_from_reciprocal_lines(s)
    # the correction to add to the vessel file's latency (the simulator's 50 ms)
    file_latency = v.transducer("center").latency
    print(f"latency {1000 * (cal['latency_correction_s'] + file_latency):.1f} +- "
          f"{1000 * cal['sigma_s']:.1f} ms (injected 150 ms)")  # fmt: skip
    assert cal["latency_correction_s"] + file_latency == pytest.approx(0.15, abs=0.02)
    assert 0 < cal["sigma_s"] < 0.02  # optimistic: it takes the nodes as independent
    with pytest.raises(ValueError):
        one_way = synthetic.SyntheticSurvey(seabed=along_slope, lines=1).make(v)[0]
        calibrate.latency_from_reciprocal_lines(
            pipeline.process(one_way, v, georef.Geodesy(36.856451, 53.369))
        )
