"""ROS_DOMAIN_ID leases: one id per test or run on this machine (no rclpy).

``allocate_domain_id()`` takes an exclusive ``fcntl`` lock on
``/tmp/morvarid-domain-locks/<id>`` for a free id in 30..101; the lock goes when the
returned ``DomainLease`` is closed or its process dies, so a crashed run never leaks its
id. Used by the test fixtures (``morvarid_common.testing``) and by campaign tasks that
start a graph (``morvarid_campaign.tasks.graph``).
"""

from __future__ import annotations

import fcntl
import os
import random
from pathlib import Path

LOCK_DIR = Path(os.environ.get("MORVARID_DOMAIN_LOCK_DIR", "/tmp/morvarid-domain-locks"))
DOMAIN_RANGE = range(30, 102)  # not 0: the default domain a user's own tools sit on


class DomainLease:
    """A held ROS_DOMAIN_ID; ``close()`` (or garbage collection) releases it."""

    def __init__(self, domain_id: int, fd: int):
        self.domain_id = domain_id
        self._fd = fd

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


def allocate_domain_id() -> DomainLease:
    """Lock and return a free ROS_DOMAIN_ID in 30..101."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_RANGE)
    random.shuffle(ids)
    for domain_id in ids:
        fd = os.open(LOCK_DIR / str(domain_id), os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return DomainLease(domain_id, fd)
    raise RuntimeError("no free ROS_DOMAIN_ID in 30..101: too many concurrent test runs")
