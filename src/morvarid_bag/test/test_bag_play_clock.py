"""PlayClock: the player's clock and pacing state machine, on made-up steady times."""

from __future__ import annotations

from morvarid_bag.play_clock import PlayClock

S = 1_000_000_000  # ns


def _items(*play_s):
    return [(int(t * S), f"/t{i}", int(t * S), b"") for i, t in enumerate(play_s)]


def _kinds(events):
    return [(k, v if k != "play" else v[0]) for k, v in events]


def test_waits_for_the_start_delay_then_the_subscribers_then_the_settle_time():
    subscribed = []
    pc = PlayClock(_items(10.0), 0, start_delay=1.0, wait_timeout=5.0, match_settle=0.5)
    assert pc.step(int(0.5 * S), lambda: ["/t0"]) == []  # start delay
    assert pc.step(2 * S, lambda: ["/t0"]) == []  # nobody subscribes yet
    assert pc.step(3 * S, lambda: subscribed) == []  # matched: settle starts
    assert _kinds(pc.step(int(3.6 * S), lambda: subscribed)) == [
        ("clock", 10 * S),
        ("play", 10 * S),
    ]
    assert pc.done


def test_gives_up_waiting_with_a_warning_after_the_wait_timeout():
    pc = PlayClock(_items(1.0), 0, start_delay=0.0, wait_timeout=2.0, match_settle=0.0)
    assert pc.step(S, lambda: ["/imu/data"]) == []
    events = pc.step(3 * S, lambda: ["/imu/data"])
    assert events[0] == ("warn", "playing although nothing subscribes to /imu/data yet")
    assert ("play", _items(1.0)[0]) in events


def test_clock_leads_each_message_and_advances_between_them_at_the_rate():
    pc = PlayClock(_items(10.0, 11.0), 0, rate=2.0, start_delay=0.0, match_settle=0.0,
                   clock_period=0.1)  # fmt: skip
    first = pc.step(0)
    assert _kinds(first) == [("clock", 10 * S), ("play", 10 * S)]
    # 0.25 s steady at x2 = 0.5 s of bag time: the clock moves, the next message waits
    assert _kinds(pc.step(int(0.25 * S))) == [("clock", int(10.5 * S))]
    # past the next message: clock = its play time (never past it), then the message
    assert _kinds(pc.step(int(0.75 * S))) == [("clock", 11 * S), ("play", 11 * S)]
    assert pc.done and pc.step(S) == []


def test_no_clock_events_when_the_clock_is_not_published():
    pc = PlayClock(_items(1.0, 1.5), 0, publish_clock=False, start_delay=0.0, match_settle=0.0)
    events = pc.step(0) + pc.step(S)
    assert [k for k, _ in events] == ["play", "play"] and pc.last_clock == -1


def test_pacing_holds_the_clock_at_the_newest_stamp_plus_max_lead():
    pc = PlayClock(_items(10.0, 20.0), 0, start_delay=0.0, match_settle=0.0, pace=True,
                   max_lead=0.3, pace_stall=0.5, pace_timeout=5.0, pace_topic="odom")  # fmt: skip
    pc.step(0)
    pc.heard(10 * S, 0)
    events = pc.step(int(0.2 * S))  # wants 10.2 s: within the lead
    assert _kinds(events) == [("clock", int(10.2 * S))]
    events = pc.step(int(0.4 * S))  # wants 10.4 s: held at 10.3 s
    assert _kinds(events) == [("clock", int(10.3 * S))]
    assert pc.counts["held_s"] > 0
    pc.heard(int(10.3 * S), int(0.45 * S))  # the consumer caught up
    assert _kinds(pc.step(int(0.5 * S))) == [("clock", int(10.4 * S))]


def test_a_stalled_consumer_gets_one_more_lead_per_pace_stall():
    pc = PlayClock(_items(10.0, 20.0), 0, start_delay=0.0, match_settle=0.0, pace=True,
                   max_lead=0.3, pace_stall=0.5, pace_timeout=5.0, pace_topic="odom")  # fmt: skip
    pc.step(0)
    pc.heard(10 * S, 0)
    pc.step(S)  # held at 10.3 s
    assert pc.counts["stall_breaks"] == 0
    pc.step(int(1.1 * S))  # held > pace_stall at the limit: extended to 10.6 s
    assert pc.counts["stall_breaks"] == 1 and pc.last_clock <= int(10.6 * S)


def test_pacing_stops_with_a_warning_when_the_consumer_falls_silent():
    pc = PlayClock(_items(10.0, 20.0), 0, start_delay=0.0, match_settle=0.0, pace=True,
                   pace_timeout=2.0, pace_topic="odometry/filtered")  # fmt: skip
    pc.step(0)
    pc.heard(10 * S, 0)
    events = pc.step(3 * S)
    assert ("warn", "odometry/filtered silent for 2 s: pacing stopped") in events
    assert not pc.pacing and pc.last_clock == 13 * S  # 3 s at x1 from 10 s: not held


def test_an_empty_bag_is_done_at_the_start():
    pc = PlayClock([], 0, start_delay=0.0, match_settle=0.0)
    assert pc.step(0) == [] and pc.done
