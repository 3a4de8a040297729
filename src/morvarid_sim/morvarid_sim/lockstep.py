"""Lockstep of the simulator with the control chain (pure; no rclpy).

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.lockstep``.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

EPS = 1e-9


def _answer(pend: deque, stamp: float) -> bool:
    """An echo stamped ``stamp`` answers every pending sample at or before it, and at
    least the oldest one; False when nothing was pending."""
    if not pend:
        return False
    pend.popleft()
    while pend and pend[0] <= stamp + EPS:
        pend.popleft()
    return True


class Lockstep:
    def __init__(
        self,
        lead: float = 0.0,
        fix_lead: float = 0.01,
        timeout: float = 0.5,
        thrust_grace: float = 0.05,
        disarm_after: int = 3,
        sensor_lead: float = 0.0,
        odometry_rate: float = 0.0,
        compass_lead: float = -1.0,
        clock: Callable[[], float] = time.monotonic,
    ):
        if sensor_lead < 0 or odometry_rate < 0:
            raise ValueError("need sensor_lead >= 0 and odometry_rate >= 0")
        if lead < 0 or fix_lead < 0 or timeout <= 0 or thrust_grace < 0 or disarm_after < 1:
            raise ValueError("need lead >= 0, fix_lead >= 0, timeout > 0, disarm_after >= 1")
        self.lead = float(lead)
        self.fix_lead = float(fix_lead)
        self.timeout = float(timeout)
        self.thrust_grace = float(thrust_grace)
        self.disarm_after = int(disarm_after)
        self.sensor_lead = float(sensor_lead)
        self.odometry_rate = float(odometry_rate)
        self._slot: int | None = None  # the last 1/odometry_rate slot an IMU epoch opened
        self._epoch_imu = False  # the outstanding epoch is an IMU one (its echo: imu/data)
        self.imu_epochs = 0
        self._sensor_pending: deque[float] = deque()  # sim times of samples not yet back
        self.compass_lead = float(compass_lead)  # < 0: no compass gate
        self._compass_pending: deque[float] = deque()
        self.compass_answers = 0
        self.sensor_answers = 0
        self.clock = clock
        self.armed = False
        self.auto = False  # control mode auto: a fix's answer ends with the mixer's thrust
        self.answered_until: float | None = None  # newest answer stamp, sim s
        self._epoch: float | None = None  # sim time of the fix epoch waiting for its answer
        self._fix_stamp: float | None = None  # gnss/fix stamp of that epoch
        self._thrust_wait_since: float | None = None  # wall time the fix answer came
        self._sides: set[int] = set()  # thrust sides heard since then
        self._frames = 0  # motor-board frames heard since then
        self._blocked_since: float | None = None  # wall time the current hold began
        self._in_a_row = 0
        self.holds = 0  # steps refused (each hold counted once)
        self.timeouts = 0
        self.disarms = 0
        self.answers = 0
        self.fix_answers = 0
        self.held_wall = 0.0  # wall seconds spent holding
        self.last_timeout = ""

    # ------------------------------------------------------------------ events
    def fix_epoch(self, t: float) -> None:
        """A GNSS epoch with a position was written at sim time ``t``."""
        # one outstanding at a time: while armed the gate has cleared the previous one
        self._epoch = float(t)
        self._epoch_imu = False
        self._fix_stamp = None
        self._thrust_wait_since = None

    def sensor_written(self, t: float) -> None:
        """An IMU sample was written intact at sim time ``t`` (gated while armed)."""
        if self.armed and self.sensor_lead > 0:
            self._sensor_pending.append(float(t))
        if self.armed and self.odometry_rate > 0:
            # the sample the EKF publishes odometry on (odometry_trigger imu): its answer
            # is awaited as a fix's is
            slot = int(t * self.odometry_rate + 1e-6)
            if slot != self._slot:
                self._slot = slot
                if self._epoch is None:
                    self._epoch = float(t)
                    self._epoch_imu = True
                    self._fix_stamp = None
                    self._thrust_wait_since = None
                    self.imu_epochs += 1

    def compass_written(self, t: float) -> None:
        """A heading sentence was written intact at ``t`` (gated with ``compass_lead``)."""
        if self.armed and self.compass_lead >= 0:
            self._compass_pending.append(float(t))

    def on_compass(self, stamp: float) -> None:
        """The driver's ``compass/heading`` came back: as ``on_sensor`` for the IMU."""
        if _answer(self._compass_pending, stamp):
            self.compass_answers += 1

    def on_sensor(self, stamp: float) -> None:
        """The driver's ``imu/data`` stamped ``stamp`` came back: it answers every
        sample written at or before its stamp, and at least the oldest one (a driver
        whose clock lags stamps early; a sample lost on the way is answered by the next)."""
        if self._epoch_imu and self._fix_stamp is None and stamp >= self._epoch - 1e-3:
            self._fix_stamp = float(stamp)  # the IMU epoch's sample is through the driver
        if _answer(self._sensor_pending, stamp):
            self.sensor_answers += 1

    def on_fix(self, stamp: float, valid: bool = True) -> None:
        """The driver's ``gnss/fix`` came back (``valid`` False: no position in it)."""
        if self._epoch is None or self._fix_stamp is not None or self._epoch_imu:
            return
        if not valid:  # nothing for the chain to answer
            self._clear_epoch()
            return
        self._fix_stamp = float(stamp)

    def on_answer(self, stamp: float) -> None:
        """A ``guidance/cmd_wrench`` stamped ``stamp`` (sim s) arrived."""
        stamp = float(stamp)
        if stamp <= 0.0:
            return
        self.answers += 1
        if self.answered_until is None or stamp > self.answered_until:
            self.answered_until = stamp
        if not self.armed:
            self.armed = True
            self._in_a_row = 0
        if (
            self._fix_stamp is not None
            and self._thrust_wait_since is None
            and stamp >= self._fix_stamp - EPS
        ):
            self.fix_answers += 1
            if self.auto:
                self._thrust_wait_since = self.clock()
                self._sides = set()
                self._frames = 0
            else:
                self._clear_epoch()

    def on_thrust_frame(self) -> None:
        """A motor-board command frame reached the simulator: the board sends one per
        thrust message, so the mixer's pair is complete with the second frame."""
        if self._thrust_wait_since is not None:
            self._frames += 1
            if self._frames >= 2:
                self._clear_epoch()

    def on_thrust(self, side: int) -> None:
        """A thrust command for ``side`` (0 port, 1 starboard) reached the simulator."""
        if self._thrust_wait_since is not None:
            self._sides.add(side)
            if len(self._sides) == 2:  # the mixer sends both: step on the pair
                self._clear_epoch()

    def set_mode(self, mode: str) -> None:
        self.auto = mode == "auto"
        if not self.auto and self._thrust_wait_since is not None:
            self._clear_epoch()

    def _clear_epoch(self) -> None:
        self._epoch = None
        self._epoch_imu = False
        self._fix_stamp = None
        self._thrust_wait_since = None

    # ------------------------------------------------------------------ gate
    def limit(self) -> float | None:
        """The latest sim time the simulator may step to now (None: no limit)."""
        if not self.armed:
            return None
        lim = None
        if self.lead > 0 and self.answered_until is not None:
            lim = self.answered_until + self.lead
        if self._epoch is not None:
            if self._thrust_wait_since is not None:
                if self.clock() - self._thrust_wait_since >= self.thrust_grace:
                    self._clear_epoch()  # answered; no thrust came (nothing changed)
                    return lim
            f = self._epoch + self.fix_lead
            lim = f if lim is None else min(lim, f)
        if self._sensor_pending:
            f = self._sensor_pending[0] + self.sensor_lead
            lim = f if lim is None else min(lim, f)
        if self._compass_pending:
            f = self._compass_pending[0] + self.compass_lead
            lim = f if lim is None else min(lim, f)
        return lim

    def may_step(self, t_next: float) -> bool:
        """May the simulator step to sim time ``t_next``? (Counts holds and timeouts.)"""
        lim = self.limit()
        now = None
        if lim is None or t_next <= lim + EPS:
            if self._blocked_since is not None:
                now = self.clock()
                self.held_wall += now - self._blocked_since
                self._blocked_since = None
                self._in_a_row = 0
            return True
        now = self.clock()
        if self._blocked_since is None:
            self._blocked_since = now
            self.holds += 1
            return False
        if now - self._blocked_since < self.timeout:
            return False
        # the chain did not answer in time: let go, count it (and say what it waited for)
        self.timeouts += 1
        if self._compass_pending and self._compass_pending[0] + self.compass_lead < t_next - EPS:
            self.last_timeout = (
                f"no compass/heading back for the sample at {self._compass_pending[0]:.2f} s"
            )
        elif self._sensor_pending and self._sensor_pending[0] + self.sensor_lead < t_next - EPS:
            self.last_timeout = (
                f"no imu/data back for the sample at {self._sensor_pending[0]:.2f} s"
            )
        elif self._epoch is None:
            self.last_timeout = f"no answer after {self.answered_until:.2f} s"
        elif self._fix_stamp is None:
            what = "IMU sample" if self._epoch_imu else "fix"
            self.last_timeout = f"no {what} back for the epoch at {self._epoch:.2f} s"
        elif self._thrust_wait_since is None:
            self.last_timeout = (
                f"no answer to the fix of {self._epoch:.2f} s (stamp {self._fix_stamp:.3f}; "
                f"newest answer {self.answered_until})"
            )
        else:
            self.last_timeout = f"no thrust pair after the fix of {self._epoch:.2f} s"
        self._in_a_row += 1
        self.held_wall += now - self._blocked_since
        self._blocked_since = None
        self._clear_epoch()
        self._sensor_pending.clear()
        self._compass_pending.clear()
        self.answered_until = t_next  # from here the lead counts again
        if self._in_a_row >= self.disarm_after:
            self.armed = False
            self.disarms += 1
        return True

    @property
    def holding(self) -> bool:
        return self._blocked_since is not None

    def stats(self) -> dict:
        return {
            "lockstep_armed": self.armed,
            "lockstep_holds": self.holds,
            "lockstep_timeouts": self.timeouts,
            "lockstep_disarms": self.disarms,
            "lockstep_fix_answers": self.fix_answers,
            "lockstep_imu_answers": self.sensor_answers,
            "lockstep_imu_epochs": self.imu_epochs,
            "lockstep_compass_answers": self.compass_answers,
            "lockstep_held_wall_s": round(self.held_wall, 2),
            "lockstep_last_timeout": self.last_timeout,
        }
