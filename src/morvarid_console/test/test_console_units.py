"""Pure parts of the console: listen rule, origins, tokens and sessions, the control
desk, MBTiles tiles (and one served through a console to a logged-in client)."""

from __future__ import annotations

import asyncio
import sqlite3

import aiohttp
import pytest
from morvarid_console.auth import Auth, Desk, check_listen, is_loopback, origins
from morvarid_console.mbtiles import MBTiles

PNG = b"\x89PNG\r\n\x1a\n" + b"tile-1-1-0"


def test_loopback_listens_plainly_and_anything_else_needs_tls():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")
    check_listen("127.0.0.1", tls=False)
    check_listen("0.0.0.0", tls=True)
    with pytest.raises(ValueError, match="needs TLS"):
        check_listen("0.0.0.0", tls=False)


def test_origins_are_exact_and_include_the_loopback_names():
    o = origins("127.0.0.1", 8088, tls=False)
    assert o == {"http://127.0.0.1:8088", "http://localhost:8088", "http://[::1]:8088"}
    assert origins("10.0.0.2", 8443, tls=True) == {"https://10.0.0.2:8443"}
    auth = Auth(o, secure=False)
    assert auth.origin_ok("http://127.0.0.1:8088")
    for bad in (None, "", "http://127.0.0.1:8089", "https://127.0.0.1:8088", "null"):
        assert not auth.origin_ok(bad)


def test_a_token_opens_one_session_and_is_replaced():
    auth = Auth(set(), secure=True)
    first = auth.token
    assert auth.redeem("wrong") is None and auth.redeem(None) is None
    sid = auth.redeem(first)
    assert sid and auth.session(sid) == 1
    assert auth.token != first and auth.redeem(first) is None  # used up
    sid2 = auth.redeem(auth.token)
    assert auth.session(sid2) == 2 and auth.session("forged") is None
    assert auth.cookie_attributes() == {
        "httponly": True, "samesite": "Strict", "secure": True, "path": "/"
    }  # fmt: skip


def test_one_page_holds_control_at_a_time():
    desk = Desk()
    assert desk.may_command(1) == (False, desk.may_command(1)[1])
    assert "no page holds control" in desk.may_command(1)[1]
    assert desk.take(1) is None and desk.may_command(1) == (True, "")
    assert desk.take(2) == 1  # page 1 lost it
    ok, why = desk.may_command(1)
    assert not ok and "page 2 holds control" in why
    assert not desk.release(1) and desk.release(2) and desk.holder is None


def _mbtiles(path, fmt="png"):
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE metadata (name text, value text)")
    db.execute("CREATE TABLE tiles (zoom_level int, tile_column int, tile_row int, tile_data blob)")
    db.executemany(
        "INSERT INTO metadata VALUES (?, ?)",
        [("name", "test chart"), ("format", fmt), ("minzoom", "0"), ("maxzoom", "1")],
    )
    # z=1, x=1, XYZ y=0 (north) is TMS row 1
    db.execute("INSERT INTO tiles VALUES (1, 1, 1, ?)", (PNG,))
    db.commit()
    db.close()
    return path


def test_mbtiles_rows_are_flipped_and_bad_files_refused(tmp_path):
    m = MBTiles(_mbtiles(tmp_path / "chart.mbtiles"))
    assert m.content_type == "image/png" and m.maxzoom == 1
    assert m.tile(1, 1, 0) == PNG and m.tile(1, 1, 1) is None and m.tile(1, 5, 0) is None
    with pytest.raises(ValueError, match="not a raster image"):
        MBTiles(_mbtiles(tmp_path / "vector.mbtiles", fmt="pbf"))
    (tmp_path / "junk.mbtiles").write_bytes(b"not sqlite at all" * 100)
    with pytest.raises(ValueError, match="not an MBTiles file"):
        MBTiles(tmp_path / "junk.mbtiles")
    with pytest.raises(ValueError, match="no such file"):
        MBTiles(tmp_path / "missing.mbtiles")


def test_the_console_serves_the_basemap_to_a_logged_in_client(
    fake_boat, console, secret_file, tmp_path
):
    boat = fake_boat()
    chart = _mbtiles(tmp_path / "chart.mbtiles")
    con = console(f"127.0.0.1:{boat.port}", "--secret-file", str(secret_file),
                  "--listen", "127.0.0.1:0", "--basemap", str(chart))  # fmt: skip
    url = con.wait_login()

    async def fetch():
        async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as s:
            async with s.get(url) as r:
                assert r.status == 200  # the redirect to the page, with the cookie
            async with s.get(con.base_url + "/tiles/1/1/0") as r:
                return r.status, r.headers["Content-Type"], await r.read()

    assert asyncio.run(fetch()) == (200, "image/png", PNG)
