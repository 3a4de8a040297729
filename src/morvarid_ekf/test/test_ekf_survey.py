"""The issue's acceptance criteria against the simulator's ground truth.

Ground truth: ``morvarid_model.hull_sim.HullSimulator`` (the simulated hull the
sim_hull_node runs) steered along a three-line survey (150 m lines 25 m apart, 180 deg
turns, 1.1 m/s) in a moderately disturbed sea (gusts 10 N, waves 10 N, moments 5 N m);
sensors from the project's error model with the sim-default GNSS (white 0.7 m plus a
Gauss-Markov bias 0.2 m / 600 s per axis, 5 Hz). All simulated, all seeded; the seeds
are the first ones (0, and 100.. for the Monte Carlo set), not picked, and the
thresholds are the issue's:

- position RMSE <= 0.4 m (horizontal: sqrt(mean(ex^2 + ey^2))), heading RMSE <= 1 deg,
  surge RMSE <= 0.05 m/s over the survey;
- a 30 s GNSS outage ends with <= 3 m error, back within 0.5 m 5 s after the fix returns;
- a single 50 m GNSS jump is rejected;
- NEES of [x, y, psi, u, v, r] inside the two-sided 95 % chi-square band on >= 90 % of
  the steps (10 Hz) of the run; and, so that it is a consistent filter and not a lucky
  run, the Monte Carlo average NEES of 8 runs inside its own 95 % band on >= 90 % of
  the steps;
- with the current option on, the estimated current within 0.05 m/s of the true one
  from two minutes on.

The GNSS bias is the floor of the position error: no sensor here observes it, so a run
whose bias is drawn 2-3 sigma out (about 13 % of seeds for the 0.4 m figure) fails the
RMSE and single-run NEES figures however good the filter is.
``bench/bench_ekf_accuracy.py`` prints the spread over many seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from morvarid_ekf.estimator import REJECTED, Estimator, GnssFix, GnssVelocity
from morvarid_ekf.synthetic import errors, nees, run_filter, simulate_survey
from morvarid_model.environment import EnvironmentParams
from scipy.stats import chi2

from morvarid_ekf.config import EkfConfig


def _env(seed: int, **kw) -> EnvironmentParams:
    return EnvironmentParams(
        gust_force=10.0, gust_moment=5.0, wave_force=10.0, wave_moment=5.0, seed=seed, **kw
    )


@pytest.fixture(scope="module")
def survey_run():
    return simulate_survey(duration=500.0, env=_env(0), seed=0)


@pytest.fixture(scope="module")
def survey(survey_run):
    return run_filter(survey_run, Estimator(EkfConfig()))


def test_ekf_survey_accuracy(survey):
    e = errors(survey)
    pos = math.sqrt(np.mean(e[:, 0] ** 2 + e[:, 1] ** 2))
    heading = math.degrees(math.sqrt(np.mean(e[:, 2] ** 2)))
    surge = math.sqrt(np.mean(e[:, 3] ** 2))
    assert survey.t[-1] - survey.t[0] > 490.0
    assert pos <= 0.4, pos
    assert heading <= 1.0, heading
    assert surge <= 0.05, surge
    assert survey.estimator.pd_repairs == 0


def test_ekf_survey_nees_in_the_95_percent_band(survey):
    z = nees(survey)
    lo, hi = chi2.ppf(0.025, 6), chi2.ppf(0.975, 6)
    inside = np.mean((z > lo) & (z < hi))
    assert inside >= 0.9, (inside, np.mean(z > hi), np.mean(z < lo))


def test_ekf_monte_carlo_average_nees_in_the_95_percent_band():
    n_runs = 8
    runs = []
    for seed in range(100, 100 + n_runs):
        run = simulate_survey(duration=200.0, env=_env(seed), seed=seed)
        runs.append(nees(run_filter(run, Estimator(EkfConfig()))))
    k = min(len(z) for z in runs)
    anees = np.mean([z[:k] for z in runs], axis=0)
    lo, hi = chi2.ppf(0.025, 6 * n_runs) / n_runs, chi2.ppf(0.975, 6 * n_runs) / n_runs
    inside = np.mean((anees > lo) & (anees < hi))
    assert inside >= 0.9, (inside, float(anees.mean()))


def test_ekf_gnss_outage_and_jump(survey_run):
    a, b = 150.0, 180.0
    evs = []
    jump_index = None
    for ev in survey_run.events:
        if isinstance(ev, (GnssFix, GnssVelocity)) and a <= ev.t < b:
            continue
        if isinstance(ev, GnssFix) and jump_index is None and ev.t >= 300.0:
            ev = ev._replace(e=ev.e + 50.0)
            jump_index = len(evs)
        evs.append(ev)
    tr = run_filter(survey_run, Estimator(EkfConfig()), events=evs)
    e = errors(tr)
    horiz = np.hypot(e[:, 0], e[:, 1])
    k_end = np.flatnonzero(tr.t < b)[-1]  # last estimate before the fix returns
    k_back = np.flatnonzero(tr.t <= b + 5.0)[-1]
    assert b - tr.t[k_end] < 0.11
    assert horiz[k_end] <= 3.0, horiz[k_end]
    assert horiz[k_back] <= 0.5, horiz[k_back]
    # the single 50 m jump: rejected, and the estimate not pulled towards it
    assert tr.outcomes[jump_index] == REJECTED
    after = (tr.t >= 300.0) & (tr.t < 310.0)
    assert np.all(horiz[after] < 1.0)


def test_ekf_water_current_estimate():
    truth_current = (0.15, -0.10)
    run = simulate_survey(
        duration=300.0,
        env=_env(0, current_east=truth_current[0], current_north=truth_current[1]),
        seed=0,
    )
    est = Estimator(EkfConfig(water_current=True))
    tr = run_filter(run, est)
    c = est.layout.c
    err = np.hypot(*(tr.x[:, c : c + 2] - tr.current).T)
    late = tr.t >= 120.0
    assert np.all(err[late] <= 0.05), float(err[late].max())
    np.testing.assert_allclose(tr.current[-1], truth_current)
