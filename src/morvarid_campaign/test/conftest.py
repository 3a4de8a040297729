"""Shared spec builders of the campaign tests (short truth-fed points: simulated)."""

from __future__ import annotations

import pytest
from morvarid_campaign.spec import spec_from_dict


def small_sweep(replicates: int = 2, **fixed) -> dict:
    return {
        "name": "test_small",
        "seed": 7,
        "sweep": {
            "mode": "grid",
            "replicates": replicates,
            "parameters": {
                "algorithm": ["los", "alos"],
                "current_north": [0.0, 0.2],
                "misalignment_deg": [0.0, 2.0],
            },
            "fixed": {"estimator": False, "mission": None, "lines": 1, "length": 25.0, **fixed},
        },
    }


@pytest.fixture(name="small_sweep")
def small_sweep_fixture():
    return small_sweep


@pytest.fixture
def sweep_spec():
    return spec_from_dict(small_sweep())
