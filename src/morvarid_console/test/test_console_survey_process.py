"""Process test: the simulated graph, its shore link, the console and a real browser.

``morvarid launch sim`` (no mission at start, auto waits for the office's start), then
``morvarid console RUN_DIR`` (the run's port and generated secret), then Debian's
chromium through Playwright: log in with the printed token, take control, click four
corners on the map, preview the plan (the boat's planner answers), send it, start; the
page shows the simulated survey's progress; abort brings the thrusters to zero in the
simulator. A screenshot is saved (``MORVARID_CONSOLE_SCREENSHOT`` names a copy, e.g.
docs/console.png). Everything here is simulated.
"""

from __future__ import annotations

import os
import shutil
import time

import pymap3d
import rclpy
from morvarid_common import contract
from morvarid_common.testing import NodeTestContext
from morvarid_console.testing import browser, wait_js
from std_msgs.msg import Float64

DATUM = contract.DEFAULT_DATUM


def _corners(width: float, height: float) -> list[list[float]]:
    out = []
    for e, n in ((0.0, 0.0), (width, 0.0), (width, height), (0.0, height)):
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *DATUM)
        out.append([float(lat), float(lon)])
    return out


def _click_latlon(page, lat: float, lon: float) -> None:
    """A real mouse click on the map where (lat, lon) is drawn."""
    pt = page.evaluate(f"() => window.morvarid.map.latLngToContainerPoint([{lat}, {lon}])")
    box = page.locator("#map").bounding_box()
    page.mouse.click(box["x"] + pt["x"], box["y"] + pt["y"])


def test_browser_plans_starts_watches_and_aborts_a_simulated_survey(
    launch, console, tmp_path, ros_domain
):
    run = launch(
        "sim", "--speedup", "3", "--duration", "400",
        "--set", "planner.mission_file=''", "--set", "mode_arbiter.auto_armed_at_start=false",
    )  # fmt: skip
    assert run.wait_for_output("nodes are up after", timeout=150), run.output()[-3000:]
    assert run.wait_for_output("shore link on 127.0.0.1:", timeout=60), run.output()[-3000:]
    thrust: dict[str, list[tuple[float, float]]] = {"port": [], "stbd": []}
    with NodeTestContext(domain_id=ros_domain) as ctx:
        probe = rclpy.create_node("console_probe", context=ctx.context)
        for side, topic in (("port", contract.THRUSTER_PORT), ("stbd", contract.THRUSTER_STBD)):
            probe.create_subscription(
                Float64, topic, lambda m, s=side: thrust[s].append((time.monotonic(), m.data)), 10
            )
        ctx.add(probe)
        assert ctx.spin_until(
            lambda: any(
                i.node_name == "planner"
                for i in probe.get_subscriptions_info_by_topic("/" + contract.MISSION_REQUEST)
            ),
            timeout=60,
        ), "the planner never subscribed to mission/request"
        con = console(str(run.run_dir), "--listen", "127.0.0.1:0")
        with ctx.spinning():
            try:
                url = con.wait_login()
                with browser() as b:
                    page = b.new_page(viewport={"width": 1400, "height": 860})
                    errors: list[str] = []
                    page.on("pageerror", lambda e: errors.append(str(e)))
                    page.goto(url)
                    wait_js(page, "window.morvarid.tel && window.morvarid.tel.lat !== null", 60)
                    assert "connected" in page.inner_text("#link-state")
                    # the sim profile's shore link labels its telemetry: the page says so
                    assert page.locator("#sim-badge").is_visible()
                    assert page.inner_text("#t-source") == "simulation"
                    assert "read-only" in page.inner_text("#control-state")
                    assert page.locator("#btn-start").is_disabled()  # read-only until taken
                    page.click("#take-control")
                    wait_js(page, "window.morvarid.you")
                    assert "you hold control" in page.inner_text("#control-state")
                    corners = _corners(40.0, 20.0)
                    page.evaluate(
                        f"() => window.morvarid.map.fitBounds({corners}, {{padding: [120, 120]}})"
                    )
                    page.click("#pick-corners")
                    for lat, lon in corners:
                        _click_latlon(page, lat, lon)
                    for i, (lat, lon) in enumerate(corners, 1):  # the clicks filled the corners
                        assert abs(float(page.input_value(f"#c{i}-lat")) - lat) < 2e-5
                        assert abs(float(page.input_value(f"#c{i}-lon")) - lon) < 2e-5
                    # a spacing wider than the area: the boat's planner refuses and says why
                    page.fill("#line-spacing", "30")
                    page.fill("#point-spacing", "1")
                    page.fill("#speed", "1.1")
                    page.click("#btn-preview")
                    refused = "document.getElementById('answer').textContent.startsWith('preview: REFUSED')"
                    wait_js(page, refused, 60)
                    assert "wider than the area" in page.inner_text("#answer")
                    page.fill("#line-spacing", "15")
                    page.click("#btn-preview")
                    previewed = (
                        "document.getElementById('answer').textContent.startsWith('preview: ok')"
                    )
                    wait_js(page, previewed, 60)
                    assert "(2 lines)" in page.inner_text("#answer"), page.inner_text("#answer")
                    assert (
                        page.evaluate("() => window.morvarid.layers.preview.getLayers().length")
                        >= 4
                    )
                    # nothing runs on a preview: the boat has no plan yet
                    assert page.evaluate("() => window.morvarid.path") is None
                    page.click("#btn-mission")
                    wait_js(
                        page,
                        "document.getElementById('answer').textContent.startsWith('mission: ok')",
                        60,
                    )
                    wait_js(
                        page, "window.morvarid.path && window.morvarid.path.lines.length === 2", 30
                    )
                    page.click("#btn-start")
                    wait_js(
                        page,
                        "document.getElementById('answer').textContent.startsWith('start: ok')",
                        30,
                    )
                    wait_js(
                        page,
                        "window.morvarid.tel.mode === 'auto' && window.morvarid.tel.lines === 2",
                        60,
                    )
                    wait_js(page, "window.morvarid.tel.fraction > 0.3", 240)
                    assert page.inner_text("#t-line").startswith("line ")
                    assert page.inner_text("#t-percent").endswith("%")
                    assert page.inner_text("#t-time-left") != "-"
                    assert page.evaluate("() => window.morvarid.trail.length") > 20
                    shot = tmp_path / "console.png"
                    page.screenshot(path=str(shot))
                    if os.environ.get("MORVARID_CONSOLE_SCREENSHOT"):
                        shutil.copy(shot, os.environ["MORVARID_CONSOLE_SCREENSHOT"])
                    assert any(abs(v) > 5.0 for _, v in thrust["port"][-20:] + thrust["stbd"][-20:])
                    page.click("#btn-abort")
                    wait_js(
                        page,
                        "document.getElementById('answer').textContent.startsWith('abort: ok')",
                        30,
                    )
                    t_abort = time.monotonic()
                    wait_js(page, "window.morvarid.tel.mode !== 'auto'", 30)
                    end = time.monotonic() + 30
                    while time.monotonic() < end:
                        late = [v for s in thrust.values() for t, v in s if t > t_abort + 1.0]
                        if len(late) >= 10 and all(v == 0.0 for v in late[-10:]):
                            break
                        time.sleep(0.1)
                    for side, samples in thrust.items():
                        late = [v for t, v in samples if t > t_abort + 1.0]
                        assert late and all(v == 0.0 for v in late[-5:]), (side, late[-10:])
                    assert errors == [], errors
                assert con.proc.poll() is None, con.output()
            finally:
                code = con.stop()
    assert code == 0, con.output()
    assert "Traceback" not in con.output(), con.output()
