"""The console's doors: token, cookie, Origin, TLS-or-loopback, the boat's secret, and a
console that outlives a dropped link and a browser closed mid-command.

A ``FakeBoat`` (the shore link's real socket server, telemetry from a thread, no ROS)
stands for the boat; the console runs as ``morvarid console`` subprocesses; the pages
are Debian's chromium through Playwright. Loopback only.
"""

from __future__ import annotations

import asyncio
import time

import aiohttp
from morvarid_console.testing import browser, wait_js

from morvarid_control import protocol as P


def _http(coro):
    return asyncio.run(coro)


async def _login(base: str, login_url: str):
    """(status, cookie value, Set-Cookie header) of one login request."""
    async with aiohttp.ClientSession(cookie_jar=aiohttp.DummyCookieJar()) as s:
        async with s.get(login_url, allow_redirects=False) as r:
            header = r.headers.get("Set-Cookie", "")
            cookie = r.cookies.get("morvarid_console")
            return r.status, (cookie.value if cookie else None), header


async def _get(url: str, cookie: str | None = None) -> int:
    headers = {"Cookie": f"morvarid_console={cookie}"} if cookie else {}
    async with aiohttp.ClientSession(cookie_jar=aiohttp.DummyCookieJar()) as s:
        async with s.get(url, headers=headers, allow_redirects=False) as r:
            return r.status


async def _ws(base: str, cookie: str | None, origin: str | None):
    """The HTTP status of a WebSocket upgrade (101 when accepted) and its first message."""
    headers = {}
    if cookie:
        headers["Cookie"] = f"morvarid_console={cookie}"
    if origin:
        headers["Origin"] = origin
    async with aiohttp.ClientSession(cookie_jar=aiohttp.DummyCookieJar()) as s:
        try:
            async with s.ws_connect(base.replace("http", "ws") + "/ws", headers=headers) as ws:
                first = await ws.receive_json(timeout=10)
                return 101, first
        except aiohttp.WSServerHandshakeError as exc:
            return exc.status, None


def test_no_cookie_wrong_origin_and_a_reused_token_get_403(fake_boat, console, secret_file):
    boat = fake_boat()
    con = console(
        f"127.0.0.1:{boat.port}", "--secret-file", str(secret_file), "--listen", "127.0.0.1:0"
    )
    url = con.wait_login()
    base = con.base_url
    # without a cookie: the page, its files, the tiles and the WebSocket are refused
    for path in ("/", "/static/console.js", "/static/vendor/leaflet/leaflet.js", "/tiles/1/0/0"):
        assert _http(_get(base + path)) == 403, path
    assert _http(_ws(base, None, base))[0] == 403
    assert _http(_get(base + "/", cookie="made-up-cookie")) == 403
    # a wrong token, then the right one (once), then the same one again
    assert _http(_login(base, base + "/login?token=wrong"))[0] == 403
    status, cookie, header = _http(_login(base, url))
    assert status == 302 and cookie
    assert "HttpOnly" in header and "SameSite=Strict" in header and "Path=/" in header
    assert _http(_login(base, url))[0] == 403  # a used token is refused
    assert "next login link" in con.output()
    assert _http(_get(base + "/", cookie=cookie)) == 200
    assert _http(_get(base + "/static/console.js", cookie=cookie)) == 200
    assert _http(_get(base + "/static/../cli.py", cookie=cookie)) in (403, 404)
    # the WebSocket: the cookie and an exact Origin
    assert _http(_ws(base, cookie, None))[0] == 403
    assert _http(_ws(base, cookie, "http://evil.example"))[0] == 403
    assert _http(_ws(base, cookie, base + "/"))[0] == 403  # not exact
    status, first = _http(_ws(base, cookie, base))
    assert status == 101 and first["type"] == "welcome"
    assert con.proc.poll() is None


async def _smuggle(base: str, cookie: str):
    """The page in control sends a start carrying another command's fields, then junk."""
    headers = {"Cookie": f"morvarid_console={cookie}", "Origin": base}
    async with aiohttp.ClientSession(cookie_jar=aiohttp.DummyCookieJar()) as s:
        async with s.ws_connect(base.replace("http", "ws") + "/ws", headers=headers) as ws:
            await ws.send_json({"type": "take_control"})
            await ws.send_json({"type": "cmd", "req": 7, "cmd": "start", "args": {
                "cmd": "gui_thrust", "port": 400.0, "stbd": 400.0, "seq": 0, "name": "x"}})  # fmt: skip
            await ws.send_str("not json")
            await ws.send_json({"type": "cmd", "req": 8, "cmd": "gui_thrust", "args": {}})
            replies, seen = [], []
            end = time.monotonic() + 30
            while len(replies) < 2 and time.monotonic() < end:
                m = await ws.receive_json(timeout=15)
                seen.append(m["type"])
                if m["type"] == "reply":
                    replies.append(m)
            assert len(replies) == 2, (replies, seen[-20:])
        async with s.get(base + "/status", headers={"Cookie": headers["Cookie"]}) as r:
            return replies, await r.json()


def test_a_page_in_control_sends_only_the_commands_and_arguments_it_may(
    fake_boat, console, secret_file
):
    boat = fake_boat()
    con = console(
        f"127.0.0.1:{boat.port}", "--secret-file", str(secret_file), "--listen", "127.0.0.1:0"
    )
    url = con.wait_login()
    _, cookie, _ = _http(_login(con.base_url, url))
    replies, status = _http(_smuggle(con.base_url, cookie))
    by_req = {r["req"]: r for r in replies}
    assert by_req[7]["ok"] and by_req[7]["reason"] == "fake boat: done"
    assert not by_req[8]["ok"] and "unknown command 'gui_thrust'" in by_req[8]["reason"]
    assert [(name, args) for _, _, name, args in boat.commands] == [("start", {})]
    assert status["counters"]["bad_page_messages"] == 1 and status["counters"]["commands"] == 1


def test_a_wrong_secret_makes_the_console_exit_with_a_clear_error(fake_boat, console, tmp_path):
    boat = fake_boat()
    wrong = tmp_path / "wrong.secret"
    wrong.write_text("not-the-boats-secret-0123456789\n")
    wrong.chmod(0o600)
    con = console(f"127.0.0.1:{boat.port}", "--secret-file", str(wrong), "--listen", "127.0.0.1:0")
    assert con.proc.wait(30) == 1
    out = con.output()
    assert "the boat refused the secret" in out and "check --secret-file" in out, out
    assert "Traceback" not in out


def test_listening_beyond_loopback_without_tls_is_refused(fake_boat, console, secret_file):
    boat = fake_boat()
    con = console(
        f"127.0.0.1:{boat.port}", "--secret-file", str(secret_file), "--listen", "0.0.0.0:0"
    )
    assert con.proc.wait(30) == 2
    out = con.output()
    assert "needs TLS (give --cert and --key)" in out, out


def test_the_console_survives_a_dropped_link_and_a_browser_closed_mid_command(
    fake_boat, console, secret_file
):
    boat = fake_boat(answer=False, simulated=False)  # telemetry not labelled simulated
    port = boat.port
    con = console(f"127.0.0.1:{port}", "--secret-file", str(secret_file), "--listen", "127.0.0.1:0")
    url = con.wait_login()
    with browser() as b:
        page = b.new_page()
        page.goto(url)
        wait_js(page, "window.morvarid.link && !window.morvarid.link.stale")
        wait_js(page, "window.morvarid.tel && window.morvarid.tel.source === 'boat'")
        assert not page.locator("#sim-badge").is_visible()  # a boat's data: no badge
        assert page.inner_text("#t-source") == "boat"
        # telemetry stops (the boat's link is silent): stale shown, then cleared
        boat.paused.set()
        wait_js(page, "window.morvarid.link.stale")
        assert "STALE" in page.inner_text("#link-state")
        assert "LINK LOST" in page.inner_text("#alerts-active")
        boat.paused.clear()
        wait_js(page, "!window.morvarid.link.stale")
        assert "connected" in page.inner_text("#link-state")
        assert page.inner_text("#alerts-active") == "no alerts"
        # the link drops (the boat's server goes away) and comes back on the same port
        boat.stop()
        wait_js(page, "!window.morvarid.link.connected")
        assert "LINK DOWN" in page.inner_text("#link-state")
        boat = fake_boat(port=port, answer=False)  # this one says its data is simulated
        wait_js(page, "window.morvarid.link.connected && !window.morvarid.link.stale", 30)
        wait_js(page, "window.morvarid.tel.simulated === true")
        assert page.locator("#sim-badge").is_visible()
        assert page.inner_text("#sim-badge") == "SIMULATED"
        assert page.inner_text("#t-source") == "simulation"
        history = page.evaluate("() => document.getElementById('alert-history').textContent")
        assert "LINK LOST" in history and "cleared" in history  # kept (in a closed details)
        # a command whose page closes before the boat answers
        page.click("#take-control")
        wait_js(page, "window.morvarid.you")
        page.click("#btn-start")
        end = time.monotonic() + 10
        while not boat.commands and time.monotonic() < end:
            time.sleep(0.05)
        assert boat.commands and boat.commands[0][2] == "start"
        page.close()
        client, cid, name, _ = boat.commands[0]
        boat.server.send(client, P.ack(cid, name, True, "armed, after the page left"))
        # a second browser logs in with the next token and commands
        boat.answer = True
        second = con.next_login(url)
        page2 = b.new_page()
        page2.goto(second)
        wait_js(page2, "window.morvarid.link && !window.morvarid.link.stale")
        assert "nobody holds control" in page2.inner_text("#control-state")
        page2.click("#take-control")
        wait_js(page2, "window.morvarid.you")
        page2.click("#btn-pause")
        wait_js(page2, "document.getElementById('answer').textContent.startsWith('pause: ok')")
    assert con.proc.poll() is None
    assert con.stop() == 0
    assert "Traceback" not in con.output(), con.output()
