"""An MBTiles file as the map's basemap: raster tiles read from its SQLite database.

MBTiles 1.3 (Mapbox's spec): table ``tiles(zoom_level, tile_column, tile_row,
tile_data)`` in TMS row order (row 0 at the south), ``metadata(name, value)`` with
``format`` png or jpg. The page asks for XYZ tiles (row 0 at the north), so the row is
flipped: ``tms_row = 2**z - 1 - y``. Vector tiles (pbf) are refused: Leaflet draws
rasters. Pure: the standard library's ``sqlite3``, opened read-only.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

TYPES = {"png": "image/png", "jpg": "image/jpeg", "jpeg": "image/jpeg", "webp": "image/webp"}


class MBTiles:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        if not self.path.is_file():
            raise ValueError(f"--basemap {self.path}: no such file")
        try:
            self.db = sqlite3.connect(
                f"file:{self.path}?mode=ro", uri=True, check_same_thread=False
            )
            meta = dict(self.db.execute("SELECT name, value FROM metadata").fetchall())
            self.db.execute("SELECT 1 FROM tiles LIMIT 1").fetchall()
        except sqlite3.DatabaseError as exc:
            raise ValueError(f"--basemap {self.path}: not an MBTiles file ({exc})") from None
        self.metadata = meta
        fmt = str(meta.get("format", "png")).lower()
        if fmt not in TYPES:
            raise ValueError(f"--basemap {self.path}: tile format {fmt!r} is not a raster image")
        self.content_type = TYPES[fmt]
        self.minzoom = int(meta.get("minzoom", 0))
        self.maxzoom = int(meta.get("maxzoom", 22))
        self.attribution = str(meta.get("attribution", meta.get("name", self.path.name)))

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        if not (0 <= z <= 30 and 0 <= x < 2**z and 0 <= y < 2**z):
            return None
        row = self.db.execute(
            "SELECT tile_data FROM tiles WHERE zoom_level=? AND tile_column=? AND tile_row=?",
            (z, x, 2**z - 1 - y),
        ).fetchone()
        return bytes(row[0]) if row else None

    def close(self) -> None:
        self.db.close()
