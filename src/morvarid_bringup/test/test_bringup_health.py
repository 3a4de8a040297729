"""GraphHealth (health.py): what the launcher prints and shows from /diagnostics."""

from morvarid_bringup.health import ERROR, OK, WARN, Diag, GraphHealth, device_state


def link(node, level, message, connected=True, port="/dev/ttyUSB0", name=None, **extra):
    values = {"port": port, "connected": str(connected), **extra}
    return Diag(f"{node}: {name or node}", level, message, values)


def test_a_warn_is_printed_once_when_it_starts_and_once_when_it_ends():
    h = GraphHealth()
    assert h.update([Diag("ekf: filter", OK, "ok")], 0.0) == []
    (line,) = h.update([Diag("ekf: filter", WARN, "no GNSS for 1.2 s: dead reckoning")], 1.0)
    assert line == "WARN ekf: filter: no GNSS for 1.2 s: dead reckoning"
    # the same episode, its numbers changing: nothing more, however long it lasts
    for t in range(2, 20):
        assert h.update([Diag("ekf: filter", WARN, f"no GNSS for {t}.2 s")], float(t)) == []
    (line,) = h.update([Diag("ekf: filter", OK, "ok")], 20.0)
    assert line == "ok again: ekf: filter: ok (was WARN for 19.0 s)"


def test_a_rise_to_error_is_printed_at_once_and_names_its_node():
    h = GraphHealth()
    h.update([Diag("gnss: gnss", WARN, "stale: no valid sentence for 1.1 s")], 0.0)
    (line,) = h.update([Diag("gnss: gnss", ERROR, "lost: no valid sentence for 5.1 s")], 4.0)
    assert line.startswith("ERROR gnss: gnss: lost")


def test_a_flapping_status_is_printed_once_per_window_with_a_count():
    h = GraphHealth(repeat_after=30.0)
    lines = []
    for k in range(20):  # bad for 0.5 s every second
        lines += h.update([Diag("imu: imu", WARN, "stale: no valid sentence for 0.3 s")], k)
        lines += h.update([Diag("imu: imu", OK, "ok: 50.0 sentences/s")], k + 0.5)
    assert lines == [
        "WARN imu: imu: stale: no valid sentence for 0.3 s",
        "ok again: imu: imu: ok: 50.0 sentences/s (was WARN for 0.5 s)",
    ]
    more = h.update([Diag("imu: imu", WARN, "stale: no valid sentence for 0.3 s")], 31.0)
    assert more == ["WARN imu: imu: stale: no valid sentence for 0.3 s (and 19 more times in 31 s)"]


def test_a_held_back_episode_that_stays_bad_is_printed_when_its_window_ends():
    h = GraphHealth(repeat_after=30.0)
    h.update([Diag("imu: imu", WARN, "stale")], 0.0)
    h.update([Diag("imu: imu", OK, "ok")], 1.0)
    assert h.update([Diag("imu: imu", WARN, "stale")], 2.0) == []  # held back
    assert h.update([Diag("imu: imu", WARN, "lost? no: stale")], 20.0) == []
    (line,) = h.update([Diag("imu: imu", WARN, "stale: no valid sentence for 29 s")], 30.5)
    assert line.startswith("WARN imu: imu: stale: no valid sentence for 29 s (for 28.5 s;")


def test_device_states_from_the_driver_link_status():
    assert (
        device_state(link("gnss", ERROR, "port not open: [Errno 2]", connected=False)) == "no port"
    )
    assert device_state(link("gnss", ERROR, "lost: no valid sentence received")) == "no data"
    assert device_state(link("gnss", WARN, "waiting for data")) == "no data"
    assert device_state(link("gnss", WARN, "sentences without data (no fix ...)")) == "no data"
    assert device_state(link("gnss", WARN, "stale: no valid sentence for 1.2 s")) == "stale"
    assert device_state(link("gnss", ERROR, "lost: no valid sentence for 6.0 s")) == "stale"
    assert device_state(link("gnss", OK, "ok: 5.0 sentences/s")) == "ok"


def test_every_port_missing_is_said_once_with_the_ports():
    h = GraphHealth(devices=["gnss", "compass", "sonar"])
    missing = "port not open: could not open port"
    lines = h.update([link("gnss", ERROR, missing, connected=False)], 0.0)
    assert not any("every device" in x for x in lines)  # not every driver reported yet
    lines = h.update([link("compass", ERROR, missing, connected=False, port="/dev/ttyUSB1")], 0.1)
    sonar = [
        link("sonar", ERROR, missing, connected=False, port=f"/dev/ttyS{k}", name=side)
        for k, side in enumerate(("port", "center", "stbd"))
    ]
    lines = h.update(sonar, 0.2)
    (summary,) = [x for x in lines if "every device" in x]
    assert summary.startswith("ERROR every device port is missing (")
    assert "gnss: gnss /dev/ttyUSB0" in summary and "sonar: stbd /dev/ttyS2" in summary
    assert summary.endswith("no sensor delivers data")
    again = h.update([link("gnss", ERROR, missing, connected=False)], 1.0)
    assert not any("every device" in x for x in again)
    assert h.summary().startswith("compass no port, gnss no port, sonar no port")


def test_no_sensor_delivers_when_ports_open_but_nothing_comes():
    h = GraphHealth(devices=["gnss", "imu"])
    lines = h.update(
        [
            link("gnss", ERROR, "lost: no valid sentence received"),
            link("imu", ERROR, "port not open: busy", connected=False),
        ],
        6.0,
    )
    assert "ERROR no sensor delivers data (gnss: gnss no data, imu: imu no port)" in lines
    lines = h.update([link("gnss", OK, "ok: 5.0 sentences/s")], 7.0)
    assert "ok again: a sensor delivers data" in lines


def test_summary_shows_devices_fix_ekf_mode_and_failsafes():
    h = GraphHealth()
    h.update(
        [
            link("gnss", OK, "ok: 5 sentences/s", fix_quality="4 RTK fixed"),
            link("sonar", OK, "ok", name="port"),
            link("sonar", WARN, "stale: no valid sentence for 1.1 s", name="stbd"),
            Diag("ekf: filter", WARN, "no GNSS for 3.0 s: dead reckoning", {"initialized": "True"}),
            Diag("mode_arbiter", WARN, "hold: gui lost", {"mode": "hold", "failsafes": "gui_lost"}),
        ],
        0.0,
    )
    s = h.summary()
    assert s.startswith("gnss ok, sonar port ok/stbd stale | fix RTK fixed | ekf no GNSS for")
    assert "mode hold | FAILSAFES gui_lost" in s
    h.update([Diag("mode_arbiter", OK, "auto", {"mode": "auto", "failsafes": "none"})], 1.0)
    assert h.summary().endswith("mode auto | failsafes none")
    h.update(
        [link("gnss", WARN, "stale: no valid sentence for 1.2 s", fix_quality="4 RTK fixed")], 2
    )
    assert "fix none" in h.summary()  # a stale receiver's last quality is not shown as current


def test_mission_answers_are_printed_and_a_refusal_stays_on_the_status_line():
    h = GraphHealth()
    (line,) = h.mission_status_text('{"accepted": true, "reason": "box planned", "lines": 3}')
    assert line == "planner: mission accepted (3 lines): box planned"
    (line,) = h.mission_status_text(
        '{"accepted": false, "reason": "a mission needs exactly 4 corners, got 2", "lines": 0}'
    )
    assert line.startswith("WARN planner: mission refused: a mission needs exactly 4 corners")
    assert "mission REFUSED: a mission needs exactly 4 corners, got 2" in h.summary()
    h.mission_status_text('{"accepted": true, "reason": "box planned", "lines": 3}')
    assert "REFUSED" not in h.summary()
    (line,) = h.mission_status_text("not json")
    assert line.startswith("WARN planner: unreadable mission/status")


def test_a_node_whose_diagnostics_stop_is_said_silent_once():
    h = GraphHealth(silent_after=8.0)
    h.update([link("gnss", OK, "ok: 5 sentences/s", fix_quality="1 GPS")], 0.0)
    h.update([Diag("ekf: filter", OK, "ok")], 0.0)
    assert h.check_silence(5.0) == []
    h.update([Diag("ekf: filter", OK, "ok")], 9.0)
    (line,) = h.check_silence(9.0)
    assert line.startswith("WARN gnss: no diagnostics for 9 s")
    assert h.check_silence(20.0) == [
        "WARN ekf: no diagnostics for 11 s (the node hangs, or its clock stopped): "
        "its last state is stale"
    ]
    assert h.summary().startswith("gnss silent | fix unknown | ekf silent")
    lines = h.update([link("gnss", OK, "ok: 5 sentences/s")], 21.0)
    assert lines == ["ok again: gnss reports its diagnostics again"]
    assert h.summary().startswith("gnss ok")
