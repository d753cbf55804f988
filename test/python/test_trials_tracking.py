# SPDX-License-Identifier: BSD-3-Clause
"""alandr.trials.tracking: cross-track error of ground-truth samples against the followed paths, per leg."""
import math

import numpy as np
import pytest

from alandr.trials.tracking import TO_BLOCK, TO_DROPOFF, TrialTracking, leg_of_state, read_tracking_csv


def _two_legs():
    t = TrialTracking()
    t.add(0.0, (0.0, 0.0, 0.0))                         # before any path: ignored
    t.start([(0.0, 0.0), (2.0, 0.0)], 'TravelToBlock', 1.0)
    for k in range(11):                                 # 0.05 m left of an x-axis path, heading along it
        t.add(1.0 + k, (0.2 * k, 0.05, 0.0))
    t.stop()
    t.add(20.0, (5.0, 5.0, 0.0))                        # between paths: ignored
    t.start([(2.0, 0.0), (2.0, 2.0)], 'TravelToDropoff', 30.0)
    for k in range(5):                                  # 0.1 m beside a y-axis path, heading 0.2 rad off it
        t.add(30.0 + k, (2.1, 0.5 * k, math.pi / 2 + 0.2))
    return t


def test_errors_are_distances_to_each_segments_path():
    t = _two_legs()
    s = t.summary()
    assert s['samples'] == 16
    assert s['mean_m'] == pytest.approx((11 * 0.05 + 5 * 0.1) / 16, abs=1e-9)
    assert s['max_m'] == pytest.approx(0.1, abs=1e-9)
    legs = t.leg_summaries()
    assert set(legs) == {TO_BLOCK, TO_DROPOFF}
    assert legs[TO_BLOCK]['mean_m'] == pytest.approx(0.05, abs=1e-9)
    assert legs[TO_DROPOFF]['max_m'] == pytest.approx(0.1, abs=1e-9)
    orientation = [r['orientation_error'] for r in t.rows() if r['leg'] == TO_DROPOFF]
    assert np.allclose(orientation, 0.2, atol=1e-9)


def test_no_samples_gives_nan_and_empty_paths_are_ignored():
    t = TrialTracking()
    t.start([], 'TravelToBlock', 0.0)
    t.add(1.0, (0.0, 0.0, 0.0))
    s = t.summary()
    assert s['samples'] == 0 and math.isnan(s['mean_m'])
    assert t.leg_summaries() == {}


def test_leg_of_state():
    assert [leg_of_state(s) for s in ('Initialise', 'Grasp', 'ReorientAtDropoff', 'Release', 'Failed')] == [
        TO_BLOCK, TO_BLOCK, TO_DROPOFF, TO_DROPOFF, 'other']


def test_csv_round_trip(tmp_path):
    t = _two_legs()
    path = tmp_path / 'seed_1.csv'
    t.write_csv(path)
    t.write_paths(tmp_path / 'seed_1_paths.csv')
    d = read_tracking_csv(path)
    assert len(d['time']) == 16
    assert d['leg'][:11] == [TO_BLOCK] * 11 and d['leg'][11:] == [TO_DROPOFF] * 5
    assert np.allclose(d['position_error'][:11], 0.05, atol=1e-5)
    assert list(np.unique(d['segment'])) == [0, 1]
    assert (tmp_path / 'seed_1_paths.csv').read_text().count('\n') == 1 + 4
    (tmp_path / 'bad.csv').write_text('time,x\n1,2\n')
    with pytest.raises(ValueError, match='bad.csv.*missing'):
        read_tracking_csv(tmp_path / 'bad.csv')


def test_every_task_state_has_a_leg():
    """Every state of the delivery machine (with the survey) is on a leg: a state that drives the base and has no
    leg leaves its drives out of Figures 17-20 (SurveyBlock did)."""
    from alandr.task.delivery import build_delivery

    class SurveyPorts:
        def survey_block(self, timeout_s):
            raise AssertionError('not run')

    states = set(build_delivery(SurveyPorts()).states)
    assert 'SurveyBlock' in states
    assert {s: leg_of_state(s) for s in states if leg_of_state(s) == 'other'} == {}


def test_the_leg_to_the_block_spans_the_whole_drive_to_the_block(tmp_path):
    """A recorded trial shaped like the unseen-office seed 7000 one: the mapping turn (0-20 s), the survey drives
    (20-110 s), a short last approach (110-120 s), the turn at the block; then the drive to the drop-off. The
    to_block samples of the CSV the figures are drawn from cover 0-130 s, every sample of it."""
    t = TrialTracking()
    drives = [('Initialise', [(0.0, 0.0), (0.0, 0.0)], 0.0, 20.0, lambda s: (0.0, 0.0, 0.3 * s)),
              ('SurveyBlock', [(0.0, 0.0), (3.0, 0.0)], 20.0, 60.0, lambda s: (0.075 * (s - 20), 0.02, 0.0)),
              ('SurveyBlock', [(3.0, 0.0), (3.0, 2.0)], 60.0, 110.0, lambda s: (3.02, 0.04 * (s - 60), 1.57)),
              ('TravelToBlock', [(3.0, 2.0), (3.5, 2.0)], 110.0, 120.0, lambda s: (3.0 + 0.05 * (s - 110), 2.0, 0.0)),
              ('ReorientAtBlock', [(3.5, 2.0)], 120.0, 130.0, lambda s: (3.5, 2.0, 0.1 * (s - 120))),
              ('TravelToDropoff', [(3.5, 2.0), (0.0, 2.0)], 150.0, 200.0, lambda s: (3.5 - 0.07 * (s - 150), 2.0, 3.1))]
    for state, path, t0, t1, pose in drives:
        t.start(path, state, t0)
        for k in range(int(t1 - t0) * 2 + 1):
            t.add(t0 + 0.5 * k, pose(t0 + 0.5 * k))
        t.stop()
    t.write_csv(tmp_path / 'seed_7000.csv')
    d = read_tracking_csv(tmp_path / 'seed_7000.csv')
    legs = np.array(d['leg'])
    block = d['time'][legs == TO_BLOCK]
    before_grasp = d['time'][d['time'] <= 130.0]
    assert (block.min(), block.max()) == (0.0, 130.0)
    assert len(block) == len(before_grasp) == 41 + 81 + 101 + 21 + 21
    assert set(legs) == {TO_BLOCK, TO_DROPOFF}           # nothing driven is left out ('other')
    assert np.all(d['time'][legs == TO_DROPOFF] >= 150.0)
    assert t.leg_summaries()[TO_BLOCK]['samples'] == len(block)


def test_motion_is_time_weighted_over_each_segments_samples():
    t = TrialTracking()
    t.start([(0.0, 0.0), (4.0, 0.0)], 'TravelToBlock', 0.0)
    for k in range(11):                        # 10 s at 0.3 m/s
        t.add(float(k), (0.3 * k, 0.0, 0.0))
    t.start([(3.0, 0.0), (3.0, 2.0)], 'TravelToDropoff', 20.0)
    for k in range(6):                         # 5 s turning on the spot, 0.3 rad/s
        t.add(20.0 + k, (3.0, 0.0, 0.3 * k))
    for k in range(1, 6):                      # then 5 s standing, 1 mm of noise, not turning
        t.add(25.0 + k, (3.0 + 0.001 * (k % 2), 0.0, 1.5))
    t.stop()
    m = t.motion()
    assert m['following_s'] == pytest.approx(20.0)            # the 10 s between the segments do not count
    assert m['still_fraction'] == pytest.approx(10.0 / 20.0)
    assert m['turning_fraction'] == pytest.approx(5.0 / 20.0)
    assert m['mean_speed_mps'] == pytest.approx((3.0 + 0.005) / 20.0)
    assert math.isnan(TrialTracking().motion()['still_fraction'])


@pytest.mark.parametrize('name', ['alandr.trials.results', 'alandr.trials.report', 'alandr.trials.tracking',
                                  'alandr.trials.processes', 'alandr.trials.shards'])
def test_docstring_examples(name):
    import doctest
    import importlib
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f'{name} has no worked example'
    assert result.failed == 0, f'{result.failed} docstring example(s) of {name} failed'
