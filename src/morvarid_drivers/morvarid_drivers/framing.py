"""NMEA 0183 stream framing and checksums: now ``morvarid_common.framing``.

Moved there so that the simulator's motor board (morvarid_sim, which the drivers' tests
use) can frame the board protocol without depending on this package; the names stay
importable from here.
"""

from morvarid_common.framing import (  # noqa: F401
    NMEA_MAX_LENGTH,
    ChecksumResult,
    Frame,
    LineAssembler,
    nmea_checksum,
    split_checksum,
    tag_block,
    with_checksum,
)
