"""preflight.check_missions: the planner's start-up mission, planned before launch."""

import pytest
import yaml
from morvarid_bringup.preflight import MissionRefused, check_missions

from morvarid_bringup.profiles import ProfileError, apply_overrides, load_profile


def test_the_default_sim_mission_passes_and_is_described(tmp_path):
    (line,) = check_missions(load_profile("sim"), tmp_path)
    assert line.startswith("mission 'caspian_field': 3 lines, ")


def test_a_refused_mission_names_the_node_and_the_planners_reason(tmp_path):
    bad = tmp_path / "narrow.yaml"
    mission = {
        "corners": [[0.0, 0.0], [40.0, 0.0], [40.0, 15.0], [0.0, 15.0]],
        "frame": "enu",
        "line_spacing": 50.0,
        "point_spacing": 1.0,
        "speed": 1.1,
    }
    bad.write_text(yaml.safe_dump({"mission": mission}))
    prof = apply_overrides(load_profile("sim"), [f"planner.mission_file={bad}"])
    with pytest.raises(MissionRefused) as exc:
        check_missions(prof, tmp_path)
    assert isinstance(exc.value, ProfileError)  # the launcher's exit 2
    assert str(exc.value).startswith("mission refused by the planner: line_spacing 50 m is wider")
    # the planner's limits are its parameters: a lower max_lines refuses the default
    prof = apply_overrides(load_profile("sim"), ["planner.max_lines=2"])
    with pytest.raises(MissionRefused, match="too many lines: 3 lines"):
        check_missions(prof, tmp_path)
    missing = apply_overrides(load_profile("sim"), ["planner.mission_file=nowhere.yaml"])
    with pytest.raises(MissionRefused, match="mission file 'nowhere.yaml' not found"):
        check_missions(missing, tmp_path)


def test_no_mission_file_no_check(tmp_path):
    prof = apply_overrides(load_profile("sim"), ["planner.mission_file="])
    assert check_missions(prof, tmp_path) == []
