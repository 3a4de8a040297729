"""Who may use the console: a one-time login token, session cookies, exact Origins.

As Jupyter does, the console prints a login link holding a random token at start; the
first request with it gets a session cookie (HttpOnly, SameSite=Strict, Secure under
TLS) and uses the token up, and the console prints the next one (for a second browser).
Every page, file and the WebSocket need that cookie; the WebSocket upgrade also needs an
``Origin`` header equal to one of the console's own origins (a page of another site
cannot drive the boat through the operator's browser). Pure: ``secrets``, ``hmac``,
``ipaddress``; no I/O.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets

COOKIE = "morvarid_console"
MAX_SESSIONS = 64


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_listen(host: str, tls: bool) -> None:
    """ValueError with the reason when ``host`` is not loopback and there is no TLS."""
    if not is_loopback(host) and not tls:
        raise ValueError(
            f"--listen {host}: listening on anything but loopback needs TLS (give --cert "
            "and --key): the login token, the session cookie and the commands would "
            "cross the network in clear"
        )


def origins(host: str, port: int, tls: bool, extra=()) -> set[str]:
    """The exact Origin values the WebSocket accepts."""
    scheme = "https" if tls else "http"
    hosts = {host if ":" not in host.strip("[]") else f"[{host.strip('[]')}]"}
    if is_loopback(host):
        hosts |= {"127.0.0.1", "localhost", "[::1]"}
    return {f"{scheme}://{h}:{port}" for h in hosts} | set(extra)


class Auth:
    """One-time login tokens and the sessions they opened."""

    def __init__(self, allowed_origins: set[str], secure: bool):
        self.allowed_origins = set(allowed_origins)
        self.secure = secure
        self.token = secrets.token_urlsafe(24)
        self._sessions: dict[str, int] = {}
        self._n = 0
        self.refused = 0

    def redeem(self, token: str | None) -> str | None:
        """A new session id for the current token (then a new token), else None."""
        if not token or not hmac.compare_digest(token.encode(), self.token.encode()):
            self.refused += 1
            return None
        self.token = secrets.token_urlsafe(24)
        self._n += 1
        sid = secrets.token_urlsafe(32)
        self._sessions[sid] = self._n
        while len(self._sessions) > MAX_SESSIONS:  # the oldest session goes
            del self._sessions[next(iter(self._sessions))]
        return sid

    def session(self, cookie: str | None) -> int | None:
        """The session number of a cookie value, or None."""
        if not cookie:
            return None
        for sid, n in self._sessions.items():
            if hmac.compare_digest(sid.encode(), cookie.encode()):
                return n
        return None

    def origin_ok(self, origin: str | None) -> bool:
        return origin is not None and origin in self.allowed_origins

    def cookie_attributes(self) -> dict:
        return {"httponly": True, "samesite": "Strict", "secure": self.secure, "path": "/"}


class Desk:
    """Which page holds control: one at a time, taken explicitly, lost when it closes."""

    def __init__(self):
        self.holder: int | None = None

    def take(self, page: int) -> int | None:
        """``page`` takes control; returns the page that lost it (or None)."""
        before, self.holder = self.holder, page
        return before if before != page else None

    def release(self, page: int) -> bool:
        if self.holder == page:
            self.holder = None
            return True
        return False

    def may_command(self, page: int) -> tuple[bool, str]:
        if self.holder == page:
            return True, ""
        if self.holder is None:
            return False, "read-only: no page holds control; press 'take control' first"
        return False, f"read-only: page {self.holder} holds control; press 'take control' first"
