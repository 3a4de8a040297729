"""The config/*.yaml parameter files match the nodes' config dataclasses."""

from __future__ import annotations

import dataclasses

import pytest
import yaml
from morvarid_common.paths import config_file
from morvarid_guidance.guidance import GuidanceConfig
from morvarid_guidance.mixer import MixerConfig
from morvarid_guidance.mixer_node import MixerNodeConfig
from morvarid_guidance.planner_node import PlannerConfig, resolve_mission_file


@pytest.mark.parametrize(
    ("file", "node", "classes", "overrides"),
    [
        ("planner.yaml", "planner", [PlannerConfig], {"mission_file": "caspian_field.yaml"}),
        ("guidance.yaml", "guidance", [GuidanceConfig], {}),
        ("mixer.yaml", "mixer", [MixerConfig, MixerNodeConfig], {}),
    ],
)
def test_parameter_files_hold_every_parameter_with_its_default(file, node, classes, overrides):
    data = yaml.safe_load(config_file("morvarid_guidance", file).read_text())
    params = data[node]["ros__parameters"]
    expected = {}
    for cls in classes:
        for f in dataclasses.fields(cls):
            expected[f.name] = overrides.get(f.name, f.default)
    assert set(params) == set(expected)
    for k, v in expected.items():
        assert params[k] == v, k
    for cls in classes:  # and the values validate
        cls(**{f.name: params[f.name] for f in dataclasses.fields(cls)}).validate()
    assert resolve_mission_file(PlannerConfig(mission_file="caspian_field.yaml").mission_file)
