"""``shore.json``: where a run's shore link listens, and the secret it was given.

The sim profile lets the shore link pick a free TCP port and generate a secret for the
run; the node writes both into ``<run dir>/shore.json`` (mode 600, written to a
temporary file and renamed, so a reader never sees half of it), and ``morvarid
shore RUN_DIR`` (or a console) reads it to connect. On the boat the port and the
secret are configured and the file, if written, names the secret's source but never
copies a configured secret. Pure: json, os, pathlib.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .protocol import SCHEMA

FILE_NAME = "shore.json"


def write_info(
    path: str | Path,
    address: str,
    port: int,
    secret: bytes | None = None,
    secret_source: str = "",
) -> Path:
    """Write ``shore.json`` atomically, readable by its owner only."""
    path = Path(path)
    info = {
        "schema": SCHEMA,
        "address": address,
        "port": int(port),
        "secret_source": secret_source,
    }
    if secret is not None:
        info["secret"] = secret.decode()
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        json.dump(info, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)
    return path


def read_info(path: str | Path) -> dict:
    """A run's ``shore.json`` (the file or its run directory); ValueError if unusable."""
    path = Path(path)
    if path.is_dir():
        path = path / FILE_NAME
    try:
        info = json.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(info, dict) or not isinstance(info.get("port"), int):
        raise ValueError(f"{path} has no port")
    info.setdefault("address", "127.0.0.1")
    return info


def connect_address(info: dict) -> str:
    """The address a client on this machine uses (0.0.0.0 / :: listen on every one)."""
    addr = str(info.get("address") or "127.0.0.1")
    return {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(addr, addr)
