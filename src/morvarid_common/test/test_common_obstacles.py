import math

import pytest
from morvarid_common.obstacles import (
    Circle,
    Polygon,
    Track,
    min_distance,
    pack_tracks,
    parse_obstacles,
    unpack_tracks,
)


def test_circle_distance_moves_with_its_velocity():
    c = Circle(10.0, 0.0, 2.0, vx=1.0)
    assert c.distance(0.0, 0.0) == pytest.approx(8.0)
    assert c.at(5.0).distance(0.0, 0.0) == pytest.approx(13.0)
    assert c.distance(10.0, 1.0) == pytest.approx(-1.0)


def test_polygon_distance_outside_and_inside():
    sq = Polygon(((0, 0), (10, 0), (10, 10), (0, 10)))
    assert sq.distance(15.0, 5.0) == pytest.approx(5.0)
    assert sq.distance(5.0, 2.0) == pytest.approx(-2.0)
    assert sq.distance(13.0, 14.0) == pytest.approx(5.0)


def test_parse_file_entries_and_errors():
    obs = parse_obstacles(
        {
            "obstacles": [
                {"circle": [0, 50, 1.5], "name": "buoy"},
                {"circle": [30, 0, 4], "velocity": [0, 1]},
                {"polygon": [[0, 0], [5, 0], [5, 5]], "name": "pier"},
            ]
        }
    )
    assert [o.kind for o in obs] == ["buoy", "vessel", "pier"]
    assert min_distance(obs, 0.0, 40.0) == pytest.approx(min(8.5, math.hypot(30, 40) - 4, 35.0))
    with pytest.raises(ValueError, match="radius"):
        parse_obstacles({"obstacles": [{"circle": [0, 0, 0]}]})
    with pytest.raises(ValueError, match="three points"):
        parse_obstacles({"obstacles": [{"polygon": [[0, 0], [1, 1]]}]})
    with pytest.raises(ValueError, match="expected"):
        parse_obstacles({"obstacles": [{"box": 1}]})
    assert min_distance([], 0, 0) == math.inf


def test_tracks_round_trip_through_the_cloud_bytes():
    tracks = [Track(1.5, -2.0, 0.75, 0.5, 0.0, 3.0, 7), Track(0, 0, 1, id=8)]
    back = unpack_tracks(pack_tracks(tracks))
    assert back == tracks
    assert unpack_tracks(pack_tracks([])) == []
