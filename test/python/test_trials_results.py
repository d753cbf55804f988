# SPDX-License-Identifier: BSD-3-Clause
"""alandr.trials.results: seeds, aggregation into results.json, atomic rewrite, reload."""
import json
import math

import pytest

from alandr.trials.results import TrialRecord, failed_record, load_results, summarize, trial_seeds, write_results


def _records():
    return [
        TrialRecord(3, True, sim_s=210.0, wall_s=75.0, collisions=0, state_durations={'Grasp': 30.0, 'Release': 10.0},
                    tracking_mean_m=0.02, tracking_max_m=0.08, tracking_samples=100),
        TrialRecord(1, True, sim_s=190.0, wall_s=65.0, collisions=0, state_durations={'Grasp': 20.0, 'Release': 12.0},
                    tracking_mean_m=0.04, tracking_max_m=0.12, tracking_samples=80),
        TrialRecord(2, False, 'Grasp: no blob: not seen', sim_s=400.0, wall_s=140.0, collisions=3,
                    state_durations={'Grasp': 180.0}, tracking_mean_m=math.nan, tracking_samples=0),
    ]


def test_seeds_are_consecutive_from_the_first():
    assert trial_seeds(1, 100) == list(range(1, 101))
    assert trial_seeds(0, 1) == [0]
    with pytest.raises(ValueError, match='--trials'):
        trial_seeds(1, 0)
    with pytest.raises(ValueError, match='--seed'):
        trial_seeds(-1, 3)


def test_summary_counts_rates_medians_and_failures():
    s = summarize(_records(), planned=5, meta={'world': 'worlds/scene1.yaml'})
    assert s['world'] == 'worlds/scene1.yaml'
    assert (s['trials'], s['successes'], s['planned'], s['complete']) == (3, 2, 5, False)
    assert s['success_rate'] == pytest.approx(2 / 3)
    assert s['median_sim_s'] == pytest.approx(210.0)
    assert s['median_wall_s'] == pytest.approx(75.0)
    assert s['median_sim_s_successes'] == pytest.approx(200.0)
    assert s['max_sim_s'] == pytest.approx(400.0)
    assert s['collision_free_trials'] == 2 and s['collision_trials'] == [2]
    # the tracking figures ignore the trial without samples (NaN mean)
    assert s['mean_tracking_error_m'] == pytest.approx(0.03)
    assert s['max_tracking_error_m'] == pytest.approx(0.12)
    assert s['state_median_s']['Grasp'] == pytest.approx(30.0)
    assert s['state_mean_s']['Release'] == pytest.approx(11.0)
    assert s['slowest_state'] == 'Grasp'
    assert s['failures'] == [{'seed': 2, 'reason': 'Grasp: no blob: not seen'}]
    assert [t['seed'] for t in s['per_trial']] == [1, 2, 3]
    assert s['per_trial'][1]['tracking_mean_m'] is None     # NaN -> null: strict JSON


def test_empty_and_complete_runs():
    s = summarize([], planned=2)
    assert (s['trials'], s['successes'], s['success_rate'], s['median_sim_s']) == (0, 0, None, None)
    assert s['complete'] is False
    s = summarize(_records(), planned=3)
    assert s['complete'] is True


def test_written_file_is_strict_json_and_reloads(tmp_path):
    path = tmp_path / 'sub' / 'results.json'
    write_results(path, _records()[:1], planned=3)
    write_results(path, _records(), planned=3)           # rewritten after every trial
    text = path.read_text()
    assert 'NaN' not in text
    data = json.loads(text)
    for key in ('trials', 'successes', 'success_rate', 'median_sim_s', 'median_wall_s', 'per_trial'):
        assert key in data
    for t in data['per_trial']:
        for key in ('seed', 'success', 'reason', 'sim_s', 'wall_s', 'tracking_mean_m', 'tracking_max_m'):
            assert key in t
    assert data['trials'] == 3
    summary, records = load_results(path)
    assert [r.seed for r in records] == [1, 2, 3]
    assert records[1].reason == 'Grasp: no blob: not seen'
    assert not list(path.parent.glob('.results.*'))     # no temporary file left


def test_failed_record_and_bad_files(tmp_path):
    r = failed_record(7, 'stack: no result within 900 s wall (hung)', wall_s=900.0)
    assert (r.seed, r.success, r.task_success, r.wall_s) == (7, False, False, 900.0)
    bad = tmp_path / 'bad.json'
    bad.write_text('{"trials": 1}')
    with pytest.raises(ValueError, match='bad.json.*per_trial'):
        load_results(bad)
    bad.write_text('{"per_trial": [{"seed": 1, "success": true, "colour": 3}]}')
    with pytest.raises(ValueError, match='colour'):
        load_results(bad)
    bad.write_text('not json')
    with pytest.raises(ValueError, match='not JSON'):
        load_results(bad)


def test_failures_are_grouped_by_kind_without_numbers():
    records = [TrialRecord(1, False, 'Grasp: no blob: not seen around (0.60, -0.20); no blob: again'),
               TrialRecord(2, True),
               TrialRecord(3, False, 'TravelToBlock: navigate: timeout after 300.0 s'),
               TrialRecord(4, False, 'Grasp: no blob: not seen around (0.75, -0.35)'),
               TrialRecord(5, False, '')]
    groups = summarize(records)['failure_groups']
    assert groups[0] == {'kind': 'Grasp: no blob: not seen around (#, #)', 'count': 2, 'seeds': [1, 4]}
    rest = {g['kind']: g['seeds'] for g in groups[1:]}
    assert rest == {'TravelToBlock: navigate: timeout after # s': [3], 'no reason': [5]}


def test_motion_and_real_time_factor_are_weighted_over_the_trials():
    r = [TrialRecord(1, True, sim_s=100.0, wall_s=20.0, following_s=60.0, still_fraction=0.5, turning_fraction=0.25,
                     mean_speed_mps=0.1),
         TrialRecord(2, True, sim_s=200.0, wall_s=80.0, following_s=20.0, still_fraction=0.1, turning_fraction=0.05,
                     mean_speed_mps=0.3),
         TrialRecord(3, False, 'crashed')]                 # neither timed nor tracked: left out
    s = summarize(r)
    assert s['following_s'] == pytest.approx(80.0)
    assert s['still_fraction'] == pytest.approx((0.5 * 60 + 0.1 * 20) / 80)
    assert s['turning_fraction'] == pytest.approx((0.25 * 60 + 0.05 * 20) / 80)
    assert s['mean_speed_mps'] == pytest.approx((0.1 * 60 + 0.3 * 20) / 80)
    assert s['rtf'] == pytest.approx(300.0 / 100.0)
    assert s['per_trial'][0]['still_fraction'] == 0.5
    empty = summarize([TrialRecord(1, False, 'crashed')])
    assert (empty['still_fraction'], empty['mean_speed_mps'], empty['rtf']) == (None, None, None)
