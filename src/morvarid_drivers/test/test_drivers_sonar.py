"""Echo sounder mapping (sonar.py): DBT/DPT + transducer offset, MTW."""

from __future__ import annotations

from dataclasses import replace

import morvarid_drivers.sonar as sonar
import pytest
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import with_checksum

CFG = sonar.SonarConfig()


def make(cfg=CFG, offset=0.3):
    return DriverCore(sonar.SonarMapper(cfg, "center", offset), sonar.SUPPORTED, cfg)


def feed(core, payloads, t=0.0):
    data = "".join(with_checksum(p) + "\r\n" for p in payloads).encode()
    return core.feed(data, t)[1]


def test_dbt_units_and_offset():
    (d,) = feed(make(), ["SDDBT,20.3,f,6.20,M,3.4,F"])
    assert d.depth == pytest.approx(6.50) and d.below_transducer == pytest.approx(6.20)
    (d,) = feed(make(), ["SDDBT,20.0,f,,M,,F"])
    assert d.below_transducer == pytest.approx(20.0 * 0.3048)
    (d,) = feed(make(), ["SDDBT,,f,,M,3.0,F"])
    assert d.below_transducer == pytest.approx(3.0 * 1.8288)


def test_dpt_offset_parameter_or_field():
    (d,) = feed(make(offset=0.4), ["SDDPT,6.20,0.30,100.0"])
    assert d.depth == pytest.approx(6.60) and d.offset == 0.4
    (d,) = feed(make(replace(CFG, use_dpt_offset=True), offset=0.4), ["SDDPT,6.20,-0.50,100.0"])
    assert d.depth == pytest.approx(5.70)


def test_dpt_preferred_and_no_bottom_is_no_data():
    core = make()
    outs = feed(core, ["SDDPT,6.20,0.30,100.0", "SDDBT,20.3,f,6.20,M,3.4,F"])
    assert [d.source for d in outs] == ["DPT"]
    assert feed(core, ["SDDPT,,0.30,100.0", "SDDBT,,f,,M,,F"], t=0.2) == []
    assert core.stats.no_data == {"DPT": 1, "DBT": 1}


def test_mtw():
    (t,) = feed(make(), ["SDMTW,19.8,C"])
    assert t.celsius == pytest.approx(19.8) and t.variance == pytest.approx(
        CFG.temperature_sigma**2
    )
    (t,) = feed(make(), ["YXMTW,68.0,F"])
    assert t.celsius == pytest.approx(20.0)
    core = make()
    assert feed(core, ["SDMTW,,C", "SDMTW,150.0,C"]) == []
    assert core.stats.rejected_total == 1 and core.stats.no_data == {"MTW": 1}


def test_config_validation():
    with pytest.raises(ValueError):
        replace(CFG, ports=["a", "b"]).validate()
    with pytest.raises(ValueError):
        replace(CFG, names=["port", "port", "stbd"]).validate()
    with pytest.raises(ValueError):
        replace(CFG, names=["port", "cent er", "stbd"]).validate()
    with pytest.raises(ValueError):
        replace(CFG, offsets=[0.3]).validate()
    ok = replace(CFG, offsets=[], frame_ids=[])
    ok.validate()
    assert ok.offset(1) == 0.0 and ok.frame_id(2) == "sonar_stbd_link"
