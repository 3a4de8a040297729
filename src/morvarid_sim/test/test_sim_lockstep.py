"""Lockstep gate of the simulator (pure): holds after a fix until the chain answers."""

from __future__ import annotations

import pytest
from morvarid_sim.lockstep import Lockstep


class FakeWall:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def armed(**kw) -> tuple[Lockstep, FakeWall]:
    wall = FakeWall()
    lock = Lockstep(clock=wall, **kw)
    lock.on_answer(0.5)  # the chain has answered once: the gate is live
    assert lock.armed
    return lock, wall


def test_not_armed_before_the_first_answer():
    lock = Lockstep(clock=FakeWall())
    lock.fix_epoch(1.0)
    assert lock.may_step(5.0)  # start-up: drivers not on their ptys yet
    assert lock.holds == 0


def test_holds_after_a_fix_until_its_answer_and_thrust_pair():
    lock, wall = armed()
    lock.set_mode("auto")
    lock.fix_epoch(1.0)
    assert lock.may_step(1.01)  # fix_lead: one step past the epoch
    assert not lock.may_step(1.02)
    assert lock.holding and lock.holds == 1
    lock.on_fix(0.98)  # the driver's stamp (its clock lags a tick)
    assert not lock.may_step(1.02)
    lock.on_answer(0.96)  # an older (timer-driven) answer does not release
    assert not lock.may_step(1.02)
    lock.on_answer(0.98)  # the fix-driven wrench
    assert not lock.may_step(1.02)  # ... the mixer's thrust pair still to come
    lock.on_thrust(0)
    assert not lock.may_step(1.02)  # one side is not the pair
    lock.on_thrust(1)
    wall.t += 0.003
    assert lock.may_step(1.02)
    assert not lock.holding
    assert lock.fix_answers == 1 and lock.timeouts == 0
    assert lock.held_wall == pytest.approx(0.003)


def test_outside_auto_the_answer_alone_releases():
    lock, _ = armed()
    lock.set_mode("hold")  # the arbiter forwards nothing at once: no thrust to wait for
    lock.fix_epoch(2.0)
    lock.on_fix(2.0)
    lock.on_answer(2.0)
    assert lock.may_step(2.5)


def test_thrust_grace_when_no_thrust_follows():
    lock, wall = armed(thrust_grace=0.05)
    lock.set_mode("auto")
    lock.fix_epoch(1.0)
    lock.on_fix(1.0)
    lock.on_answer(1.0)
    assert not lock.may_step(1.05)
    wall.t += 0.06
    assert lock.may_step(1.05)
    assert lock.timeouts == 0


def test_a_no_fix_epoch_is_not_waited_for():
    lock, _ = armed()
    lock.fix_epoch(1.0)
    lock.on_fix(1.0, valid=False)
    assert lock.may_step(1.5)


def test_timeout_lets_go_counts_and_disarms_after_three_in_a_row():
    lock, wall = armed(timeout=0.5, disarm_after=3)
    for k in range(3):
        t = 1.0 + k
        lock.fix_epoch(t)
        assert not lock.may_step(t + 0.02)
        wall.t += 0.4
        assert not lock.may_step(t + 0.02)
        wall.t += 0.2
        assert lock.may_step(t + 0.02)  # let go after 0.5 s wall
        assert lock.timeouts == k + 1
    assert not lock.armed and lock.disarms == 1
    assert "no fix back" in lock.last_timeout
    lock.fix_epoch(5.0)
    assert lock.may_step(9.0)  # stood down: runs free
    lock.on_answer(5.0)  # the chain is back: armed again
    assert lock.armed
    lock.fix_epoch(5.2)
    assert not lock.may_step(5.3)


def test_a_new_epoch_replaces_a_stale_one():
    lock, _ = armed()
    lock.fix_epoch(1.0)
    lock.fix_epoch(1.2)
    lock.on_fix(1.19)
    lock.on_answer(1.19)
    assert lock.may_step(1.25)


def test_lead_gate_optional():
    lock, _ = armed(lead=0.1)
    assert lock.may_step(0.6)
    assert not lock.may_step(0.61)  # 0.5 + 0.1
    lock.on_answer(0.6)
    assert lock.may_step(0.7)


def test_bad_arguments():
    with pytest.raises(ValueError):
        Lockstep(timeout=0.0)
    with pytest.raises(ValueError):
        Lockstep(lead=-1.0)


def test_imu_gate_holds_one_sample_past_the_last_not_yet_back():
    lock, wall = armed(sensor_lead=0.02)
    lock.sensor_written(1.00)
    assert lock.may_step(1.02)  # the next sample may be written while this one travels
    lock.sensor_written(1.02)
    assert not lock.may_step(1.03)  # the driver is behind: hold
    lock.on_sensor(0.99)  # its clock lags: stamped early, still answers the oldest
    assert lock.may_step(1.03) and lock.may_step(1.04)
    assert not lock.may_step(1.05)
    lock.on_sensor(1.02)
    assert lock.may_step(1.05)
    assert lock.sensor_answers == 2 and lock.timeouts == 0


def test_a_lost_imu_sample_is_answered_by_the_next():
    lock, _ = armed(sensor_lead=0.02)
    for t in (1.00, 1.02, 1.04):
        lock.sensor_written(t)
    lock.on_sensor(1.04)  # 1.00 and 1.02 never came back: the newer sample answers them
    assert lock.may_step(10.0)


def test_imu_gate_lets_go_after_the_timeout_and_says_why():
    lock, wall = armed(sensor_lead=0.02, timeout=0.5)
    lock.sensor_written(1.00)
    assert not lock.may_step(1.03)
    wall.t += 0.6
    assert lock.may_step(1.03)
    assert lock.timeouts == 1
    assert "imu/data" in lock.last_timeout
    assert lock.may_step(1.04)  # the pending sample was let go with it


def test_imu_gate_off_by_zero_lead_and_before_arming():
    lock, _ = armed()  # sensor_lead 0
    lock.sensor_written(1.0)
    assert lock.may_step(5.0)
    idle = Lockstep(clock=FakeWall(), sensor_lead=0.02)
    idle.sensor_written(1.0)  # not armed: start-up, the driver may not be on its pty yet
    idle.on_answer(0.5)
    assert idle.may_step(5.0)


def test_odometry_epochs_hold_the_first_imu_sample_of_each_slot_until_its_thrust():
    lock, wall = armed(odometry_rate=20.0)
    lock.set_mode("auto")
    lock.sensor_written(1.00)  # opens slot 20: the EKF publishes odometry on this sample
    assert lock.may_step(1.01)  # fix_lead
    assert not lock.may_step(1.02)
    lock.on_answer(1.00)  # a wrench before the sample came back through the driver
    assert not lock.may_step(1.02)
    lock.on_sensor(1.00)  # imu/data stamped with the sample's TAG time
    assert not lock.may_step(1.02)
    lock.on_answer(1.00)  # the wrench made of that sample's odometry
    assert not lock.may_step(1.02)
    lock.on_thrust(0)
    lock.on_thrust(1)
    assert lock.may_step(1.02)
    lock.sensor_written(1.02)  # same slot (1.00-1.05): no epoch
    lock.sensor_written(1.04)
    assert lock.may_step(1.05)
    lock.sensor_written(1.06)  # slot 21
    assert not lock.may_step(1.08)
    assert lock.stats()["lockstep_imu_epochs"] == 2


def test_a_fix_epoch_in_the_same_step_answers_the_slot_too():
    lock, wall = armed(odometry_rate=20.0)
    lock.fix_epoch(2.00)
    lock.sensor_written(2.00)  # the slot is taken by the fix's epoch
    assert lock.stats()["lockstep_imu_epochs"] == 0
    lock.on_sensor(2.00)  # an IMU echo does not stand in for the fix's
    assert not lock.may_step(2.02)
    lock.on_fix(2.00)
    lock.on_answer(2.00)
    assert lock.may_step(2.02)  # outside auto the answer alone releases


def test_compass_gate_holds_at_the_heading_until_it_is_back():
    lock, wall = armed(compass_lead=0.0)
    lock.compass_written(3.01)
    assert not lock.may_step(3.02)  # lead 0: not one step past it
    lock.on_compass(3.01)
    assert lock.may_step(3.02)
    assert lock.stats()["lockstep_compass_answers"] == 1
    lock.compass_written(3.11)
    wall.t += 1.0
    assert not lock.may_step(3.12)  # the hold begins
    wall.t += 1.0
    assert lock.may_step(3.12) and "compass/heading" in lock.last_timeout
    off, _ = armed()  # compass_lead < 0: no gate
    off.compass_written(1.0)
    assert off.may_step(5.0)


def test_through_the_board_the_pair_is_two_frames():
    lock, wall = armed()
    lock.set_mode("auto")
    lock.fix_epoch(1.0)
    lock.on_fix(1.0)
    lock.on_answer(1.0)
    lock.on_thrust_frame()  # the port message's frame (starboard still the old one)
    assert not lock.may_step(1.02)
    lock.on_thrust_frame()
    assert lock.may_step(1.02)
    lock.on_thrust_frame()  # no epoch waiting: nothing to do
    assert lock.may_step(1.03)
