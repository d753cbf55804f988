# SPDX-License-Identifier: BSD-3-Clause
"""alandr.trials.report (report.md) and alandr.trials.plots (Figures 17-20 PNGs) from made-up trials."""
import math

import pytest

from alandr.trials.plots import plot_trial
from alandr.trials.report import render_report
from alandr.trials.results import TrialRecord, summarize
from alandr.trials.tracking import TrialTracking


def _summary(planned=4):
    records = [TrialRecord(s, s != 2, '' if s != 2 else 'TravelToBlock: blocked | twice', sim_s=200.0 + s,
                           wall_s=70.0 + s, collisions=0, block_distance_m=0.02,
                           state_durations={'TravelToBlock': 60.0 + s, 'Grasp': 30.0, 'CustomState': 1.0},
                           tracking_mean_m=0.03, tracking_max_m=0.1, tracking_samples=10,
                           start=[-2.7, -2.0, 0.5], block=[0.6, -0.2, 0.3]) for s in (1, 2, 3)]
    return summarize(records, planned=planned, meta={'world': '/w/scene1.yaml', 'mode': 'slam', 'rate': 3.0})


def test_report_has_table_1_a_row_per_trial_and_the_failures():
    text = render_report(_summary(), plots=['plots/seed_1_fig17.png'])
    assert '| Number of Trials | Number of Successes | Percent Success |' in text
    assert '| 3 | 2 | 66.7 |' in text
    assert 'Incomplete run: 3 of 4' in text
    trials = text.split('## Trials')[1].split('## Time per state and trial')
    for section in trials:                    # a row per trial in the trial table and in the per-state table
        assert [line.split('|')[1].strip() for line in section.splitlines() if line.startswith('| ')][2:] == [
            '1', '2', '3']
    assert 'blocked \\| twice' in text        # a | in a reason does not break the table
    assert '| TravelToBlock: blocked \\| twice | 1 | 2 |' in text     # the failure kinds with their seeds
    assert text.index('TravelToBlock |') < text.index('CustomState |')   # mission order first
    assert '![plots/seed_1_fig17.png](plots/seed_1_fig17.png)' in text
    assert 'slowest state (median) | TravelToBlock' in text


def test_complete_run_without_failures():
    s = summarize([TrialRecord(5, True, sim_s=100.0, wall_s=40.0)], planned=1)
    text = render_report(s)
    assert 'Incomplete' not in text
    assert '| 1 | 1 | 100.0 |' in text
    assert '## Failures\n\nNone.' in text


def _tracking_csv(path, legs=('TravelToBlock', 'TravelToDropoff')):
    t = TrialTracking()
    for k, state in enumerate(legs):
        t.start([(0.0, k), (3.0, k)], state, 100.0 * k)
        for i in range(30):
            t.add(100.0 * k + i, (0.1 * i, k + 0.02 * math.sin(i), 0.05))
    t.write_csv(path)


def test_plots_write_four_figures_for_a_trial_with_both_legs(tmp_path):
    csv = tmp_path / 'seed_1.csv'
    _tracking_csv(csv)
    written = plot_trial(csv, tmp_path / 'plots', 'seed_1')
    assert [p.name for p in written] == ['seed_1_fig17.png', 'seed_1_fig18.png', 'seed_1_fig19.png',
                                         'seed_1_fig20.png']
    for p in written:
        assert p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and p.stat().st_size > 5000


def test_plots_skip_a_leg_without_samples_and_refuse_bad_csv(tmp_path):
    csv = tmp_path / 'seed_2.csv'
    _tracking_csv(csv, legs=('TravelToBlock',))
    assert [p.name for p in plot_trial(csv, tmp_path, 'seed_2')] == ['seed_2_fig17.png', 'seed_2_fig19.png']
    (tmp_path / 'bad.csv').write_text('a,b\n')
    with pytest.raises(ValueError, match='bad.csv'):
        plot_trial(tmp_path / 'bad.csv', tmp_path, 'x')
