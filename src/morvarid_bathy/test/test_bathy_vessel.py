"""The vessel file: the simulated boat's matches the simulator and the sonar driver;
bad files are refused with the key named."""

from __future__ import annotations

import copy

import pytest
import yaml
from morvarid_bathy import vessel
from morvarid_common.paths import config_file

from morvarid_sim.config import SimConfig


@pytest.fixture(scope="module")
def doc():
    return yaml.safe_load(vessel.default_path().read_text())


def test_simulated_boat_file_matches_the_simulator_geometry():
    v = vessel.load(vessel.default_path())
    sim = SimConfig()
    assert v.simulated is True and "simulated" in v.name
    for name, xy in (("port", sim.sonar_port_xy), ("center", sim.sonar_center_xy),
                     ("stbd", sim.sonar_stbd_xy)):  # fmt: skip
        t = v.transducer(name)
        assert list(t.lever_arm[:2]) == pytest.approx(xy)
        assert t.draft == pytest.approx(sim.sonar_transducer_depth)
        assert t.lever_arm[2] == pytest.approx(-sim.sonar_transducer_depth)
        assert t.sigma_a == pytest.approx(sim.sonar_noise)
    assert v.antenna_lever_arm == (0.0, 0.0, 0.0)  # the simulator's fix is of base_link


def test_obstacle_sensor_mounts_match_the_simulator():
    v = vessel.load(vessel.default_path())
    sim = SimConfig()
    assert v.lidar is not None and v.lidar.frame_id == sim.lidar_frame
    assert [*v.lidar.xyz, v.lidar.yaw_deg] == pytest.approx(sim.lidar_mount)
    ring = yaml.safe_load(sim.ultrasonic_mounts)
    assert len(v.ultrasonic) == len(ring) == 8
    for i, (m, s) in enumerate(zip(v.ultrasonic, ring, strict=True)):
        assert m.frame_id == f"ultrasonic_{i}_link"
        assert [*m.xyz, m.yaw_deg] == pytest.approx(s)
    assert v.hull_draft == pytest.approx(sim.hull_draft)


def test_published_offsets_are_the_sonar_drivers_offsets():
    v = vessel.load(vessel.default_path())
    doc = yaml.safe_load(config_file("morvarid_drivers", "sonar.yaml").read_text())
    p = doc["sonar"]["ros__parameters"]
    for name, off in zip(p["names"], p["offsets"], strict=True):
        assert v.transducer(name).published_offset == pytest.approx(off)


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d["transducers"]["port"].update(drfat=0.3), "unknown keys"),
        (lambda d: d["transducers"]["port"].update(draft=0.5), "disagree"),
        (lambda d: d["vessel"].pop("simulated"), "simulated"),
        (lambda d: d["transducers"]["stbd"].update(lever_arm=[0.0, -0.6]), "[x, y, z]"),
        (lambda d: d["transducers"]["stbd"].update(latency="fast"), "must be a number"),
        (lambda d: d["sound_speed"].update(source="guess"), "sound_speed.source"),
        (lambda d: d["water_level"].update(datum=" "), "chart datum"),
        (lambda d: d["squat"].update(speeds=[0.0, 2.0, 1.0], values=[0, 0, 0]), "increase"),
        (lambda d: d["vessel"].update(position_reference="mast"), "position_reference"),
        (lambda d: d.update(extra={}), "unknown keys"),
        (lambda d: d["lidar"].update(mount=[0, 0, 1]), "yaw_deg"),
        (lambda d: d["ultrasonic"].update(mounts=[[0, 0, 0, "aft"]]), "must be a number"),
        (lambda d: d["vessel"].update(draft=-1), "vessel.draft"),
    ],
)
def test_bad_vessel_files_are_refused_with_a_reason(doc, edit, words):
    d = copy.deepcopy(doc)
    edit(d)
    with pytest.raises(vessel.VesselConfigError) as exc:
        vessel.from_dict(d)
    assert words in str(exc.value)


def test_relative_files_are_resolved_next_to_the_vessel_file(doc, tmp_path):
    d = copy.deepcopy(doc)
    d["sound_speed"].update(source="profile", profile_file="cast.csv")
    d["water_level"].update(source="gauge", gauge_file="tide.csv", datum="LAT")
    p = tmp_path / "boat.yaml"
    p.write_text(yaml.safe_dump(d))
    v = vessel.load(p)
    assert v.sound_speed.profile_file == str(tmp_path / "cast.csv")
    assert v.water_level.gauge_file == str(tmp_path / "tide.csv")
    with pytest.raises(vessel.VesselConfigError):
        vessel.load(tmp_path / "missing.yaml")
