"""The console's web server (aiohttp): the page, its files, the tiles and one WebSocket.

Routes: ``/login?token=T`` (token -> session cookie, then ``/``), ``/`` (the page),
``/static/...`` (its JavaScript, CSS and the vendored Leaflet), ``/tiles/z/x/y``
(the MBTiles basemap, if given), ``/status`` (counters, JSON) and ``/ws``. Every route but ``/login`` needs the
session cookie (403 without); ``/ws`` also needs an exact Origin (auth.py). Over the
WebSocket the page gets the boat's telemetry, path and events as the boat sent them
(the same JSON lines, relayed), the link state at 2 Hz and the answers to its commands;
it sends ``take_control``, ``release_control`` and ``cmd``. A message is encoded once
(UTF-8 bytes) and the same bytes go to every page as a WebSocket text frame, without
permessage-deflate (no per-page compression); each page has a bounded send queue and
a sender task of its own: a slow page loses telemetry, never stalls the others.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

from aiohttp import WSMsgType, web

from morvarid_control import protocol as P

from .auth import COOKIE, Auth, Desk

STATIC = Path(__file__).resolve().parent / "static"
# the commands a page may send, each with the arguments it may carry (others are dropped)
_MISSION_ARGS = ("corners", "line_spacing", "point_spacing", "speed", *P.MISSION_OPTIONAL)
PAGE_COMMANDS = {"mission": _MISSION_ARGS, "preview": _MISSION_ARGS, "start": (),
                 "pause": (), "resume": (), "abort": (), "set_mode": ("mode",)}  # fmt: skip
PAGE_MODES = ("hold", "return", "stop", "auto")
RELAYED = ("telemetry", "path", "event")
HEADERS = {
    "Content-Security-Policy": (
        "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
        "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'self'"
    ),
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}


def _encode(msg: dict) -> bytes:
    return json.dumps(msg, separators=(",", ":")).encode()


class Page:
    def __init__(self, pid: int, ws: web.WebSocketResponse, depth: int):
        self.id, self.ws = pid, ws
        self.queue: asyncio.Queue = asyncio.Queue(maxsize=depth)
        self.dropped = 0

    def put(self, data: bytes) -> None:
        try:
            self.queue.put_nowait(data)
        except asyncio.QueueFull:
            self.dropped += 1


class Console:
    """State shared by the pages: the link, the last path and telemetry, who commands."""

    def __init__(self, auth: Auth, link=None, basemap=None, stale_after=2.0, queue_depth=64):
        self.auth, self.link, self.basemap = auth, link, basemap
        self.stale_after = stale_after
        self.queue_depth = queue_depth
        self.desk = Desk()
        self.pages: dict[int, Page] = {}
        self._next = 1
        self.last_path: bytes | None = None
        self.last_telemetry: bytes | None = None
        self.area: list | None = None
        self.counters = {"relayed": 0, "commands": 0, "refused_http": 0, "ws_refused": 0,
                         "bad_page_messages": 0, "dropped": 0}  # fmt: skip

    # ------------------------------------------------------------------ from the boat
    def on_boat_message(self, msg: dict, line: bytes) -> None:
        kind = msg.get("type")
        if kind not in RELAYED:
            return
        data = line.strip()  # the boat's UTF-8 JSON line, relayed as it came: no re-encoding
        if kind == "path":
            self.last_path = data
        elif kind == "telemetry":
            self.last_telemetry = data
        for page in self.pages.values():
            page.put(data)
        self.counters["relayed"] += 1

    def on_link_state(self) -> None:
        self.broadcast(self.link_message())

    def link_message(self) -> dict:
        link = self.link
        age = link.age() if link else None
        connected = bool(link and link.connected)
        stale = not connected or age is None or age > self.stale_after
        return {
            "type": "link",
            "connected": connected,
            "age": None if age is None else round(age, 2),
            "stale": stale,
            "stale_after": self.stale_after,
            "reason": link.reason if link else "no boat",
            "boat": f"{link.host}:{link.port}" if link else None,
        }

    def broadcast(self, msg: dict) -> None:
        data = _encode(msg)
        for page in self.pages.values():
            page.put(data)

    def control_messages(self) -> None:
        for page in self.pages.values():
            page.put(_encode(self._control(page.id)))

    def _control(self, pid: int) -> dict:
        return {"type": "control", "page": pid, "you": self.desk.holder == pid,
                "holder": self.desk.holder, "pages": len(self.pages)}  # fmt: skip

    async def ticker(self) -> None:
        while True:
            await asyncio.sleep(0.5)
            self.broadcast(self.link_message())

    # ------------------------------------------------------------------ HTTP
    def _session(self, request: web.Request) -> int | None:
        return self.auth.session(request.cookies.get(COOKIE))

    def _forbidden(self, why: str) -> web.Response:
        self.counters["refused_http"] += 1
        return web.Response(status=403, text=f"403 forbidden: {why}\n", headers=HEADERS)

    async def login(self, request: web.Request) -> web.StreamResponse:
        sid = self.auth.redeem(request.query.get("token"))
        if sid is None:
            return self._forbidden(
                "this login token is wrong or used up: open the newest link the console printed"
            )
        print(f"morvarid console: a browser logged in; next login link: {self.login_url()}",
              flush=True)  # fmt: skip
        resp = web.HTTPFound("/", headers=HEADERS)
        resp.set_cookie(COOKIE, sid, **self.auth.cookie_attributes())
        return resp

    def login_url(self) -> str:
        return f"{self.base_url}/login?token={self.auth.token}"

    async def index(self, request: web.Request) -> web.StreamResponse:
        if self._session(request) is None:
            return self._forbidden("no session: log in with the link the console printed")
        return web.FileResponse(STATIC / "index.html", headers=HEADERS)

    async def static(self, request: web.Request) -> web.StreamResponse:
        if self._session(request) is None:
            return self._forbidden("no session")
        path = (STATIC / request.match_info["path"]).resolve()
        if not path.is_file() or STATIC not in path.parents:
            raise web.HTTPNotFound()
        return web.FileResponse(path, headers=HEADERS)

    async def tile(self, request: web.Request) -> web.StreamResponse:
        if self._session(request) is None:
            return self._forbidden("no session")
        if self.basemap is None:
            raise web.HTTPNotFound()
        m = request.match_info
        data = self.basemap.tile(int(m["z"]), int(m["x"]), int(m["y"]))
        if data is None:
            raise web.HTTPNotFound()
        return web.Response(body=data, content_type=self.basemap.content_type)

    # ------------------------------------------------------------------ WebSocket
    async def websocket(self, request: web.Request) -> web.StreamResponse:
        if self._session(request) is None:
            self.counters["ws_refused"] += 1
            return self._forbidden("no session")
        if not self.auth.origin_ok(request.headers.get("Origin")):
            self.counters["ws_refused"] += 1
            return self._forbidden(f"Origin {request.headers.get('Origin')!r} is not this console")
        # a ping every 60 s, closed without a pong within 30 s: a starved browser (20
        # pages on a loaded 2-core machine in the bench) missed aiohttp's 10 s at 20 s
        ws = web.WebSocketResponse(heartbeat=60.0, max_msg_size=1 << 16, compress=False)
        await ws.prepare(request)
        page = Page(self._next, ws, self.queue_depth)
        self._next += 1
        self.pages[page.id] = page
        sender = asyncio.create_task(self._send_loop(page))
        page.put(_encode(self._welcome(page.id)))
        for data in (self.last_path, self.last_telemetry):
            if data:
                page.put(data)
        if self.area:
            page.put(_encode({"type": "area", "corners": self.area}))
        self.control_messages()
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    continue
                try:
                    req = json.loads(msg.data)
                except (ValueError, RecursionError):
                    req = None
                if isinstance(req, dict):
                    self._from_page(page, req)
                else:
                    self.counters["bad_page_messages"] += 1
        finally:
            self.pages.pop(page.id, None)
            if self.desk.release(page.id):
                self.broadcast(
                    {"type": "note", "text": f"page {page.id} closed: nobody holds control"}
                )
            self.control_messages()
            sender.cancel()
        return ws

    def _welcome(self, pid: int) -> dict:
        return {
            "type": "welcome",
            "page": pid,
            "basemap": None
            if self.basemap is None
            else {
                "attribution": self.basemap.attribution,
                "minzoom": self.basemap.minzoom,
                "maxzoom": self.basemap.maxzoom,
            },  # fmt: skip
            "link": self.link_message(),
        }

    async def _send_loop(self, page: Page) -> None:
        try:
            while True:
                data = await page.queue.get()
                await page.ws.send_frame(data, WSMsgType.TEXT)
        except (ConnectionError, RuntimeError, asyncio.CancelledError):
            return

    def _from_page(self, page: Page, req: dict) -> None:
        kind = req.get("type")
        if kind == "take_control":
            lost = self.desk.take(page.id)
            if lost is not None:
                self.broadcast(
                    {"type": "note", "text": f"page {page.id} took control from page {lost}"}
                )
            self.control_messages()
        elif kind == "release_control":
            self.desk.release(page.id)
            self.control_messages()
        elif kind == "cmd":
            asyncio.create_task(self._command(page, req))
        else:
            self.counters["bad_page_messages"] += 1

    async def _command(self, page: Page, req: dict) -> None:
        name, rid = req.get("cmd"), req.get("req")
        args = req.get("args") if isinstance(req.get("args"), dict) else {}
        ok, why = self.desk.may_command(page.id)
        if ok and (not isinstance(name, str) or name not in PAGE_COMMANDS):
            ok, why = False, f"unknown command {str(name)[:40]!r}"
        if ok and name == "set_mode" and args.get("mode") not in PAGE_MODES:
            ok, why = False, f"set_mode needs a mode of {', '.join(PAGE_MODES)}"
        if not ok:
            page.put(
                _encode({"type": "reply", "req": rid, "cmd": name, "ok": False, "reason": why})
            )
            return
        self.counters["commands"] += 1
        args = {k: v for k, v in args.items() if k in PAGE_COMMANDS[name]}
        if self.link is None:
            ack = {"ok": False, "reason": "no boat"}
        else:
            ack = await self.link.command(name, args)
        reply = {"type": "reply", "req": rid, "cmd": name, "ok": bool(ack.get("ok")),
                 "reason": ack.get("reason"), "lines": ack.get("lines"), "mode": ack.get("mode")}  # fmt: skip
        if name == "preview" and ack.get("path"):
            reply["path"] = ack["path"]
        if name == "mission" and ack.get("ok"):
            self.area = args.get("corners")
            self.broadcast({"type": "area", "corners": self.area})
        if page.id in self.pages:  # the page may have closed while the boat answered
            page.put(_encode(reply))
        note = f"page {page.id}: {name} {'ok' if reply['ok'] else 'REFUSED'}: {reply['reason']}"
        self.broadcast({"type": "note", "text": note})

    async def status(self, request: web.Request) -> web.StreamResponse:
        """The console's counters, link and pages as JSON (for a look from a script)."""
        if self._session(request) is None:
            return self._forbidden("no session")
        counters = dict(self.counters, dropped=sum(p.dropped for p in self.pages.values()))
        return web.json_response(
            {"counters": counters, "link": self.link_message(), "pages": len(self.pages),
             "holder": self.desk.holder, "connects": self.link.connects if self.link else 0},
            headers=HEADERS,
        )  # fmt: skip

    def app(self) -> web.Application:
        app = web.Application(client_max_size=1 << 16)
        app.router.add_get("/login", self.login)
        app.router.add_get("/", self.index)
        app.router.add_get("/ws", self.websocket)
        app.router.add_get("/status", self.status)
        app.router.add_get(r"/tiles/{z:\d+}/{x:\d+}/{y:\d+}", self.tile)
        app.router.add_get("/static/{path:.+}", self.static)
        return app
