# SPDX-License-Identifier: BSD-3-Clause
"""run_trials --shard K/N and alandr.trials.shards without a master: the shares partition the seeds, bad --shard
values are refused, a shard's run deals only its share and says so in its results.json and report.md."""
import doctest
import json

import pytest

from alandr.tools import run_trials
from alandr.trials import shards
from alandr.trials.results import TrialRecord, write_results
from alandr.trials.shards import parse_shard, seed_text, shard_seeds


@pytest.mark.parametrize('first, trials, n', [(1, 1, 1), (1, 10, 3), (0, 7, 7), (5, 100, 8), (1, 3, 5), (17, 2, 10),
                                              (1, 30, 30), (1, 31, 2)])
def test_shards_partition_the_seeds_exactly(first, trials, n):
    shares = [shard_seeds(first, trials, k, n) for k in range(1, n + 1)]
    every = [s for share in shares for s in share]
    assert sorted(every) == list(range(first, first + trials))        # none left out ...
    assert len(every) == len(set(every))                                # ... none twice
    assert max(map(len, shares)) - min(map(len, shares)) <= 1          # balanced; N > T: shards K > T are empty
    assert all(share == sorted(share) for share in shares)
    assert [len(share) for share in shares].count(0) == max(0, n - trials)
    # round-robin: a seed's shard does not depend on T, so a longer run keeps every finished seed in its shard
    for k in range(1, n + 1):
        assert set(shares[k - 1]) <= set(shard_seeds(first, trials + 13, k, n))


def test_shard_values_are_parsed_and_bad_ones_refused_by_name(capsys):
    assert parse_shard('1/1') == (1, 1) and parse_shard('3/8') == (3, 8)
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '9', '--seed', '1', '--out', 'o', '--shard', '3/4'])
    assert args.shard == (3, 4)
    for bad, why in (('0/3', 'K (this shard) must be between 1 and N = 3, got 0'),
                     ('4/3', 'K (this shard) must be between 1 and N = 3, got 4'),
                     ('a/b', 'expected K/N'), ('2/0', 'N (the number of shards) must be at least 1, got 0'),
                     ('3', 'expected K/N'), ('-1/3', 'expected K/N')):
        with pytest.raises(SystemExit) as exit_:
            run_trials.parse_args(['--world', 'w', '--trials', '9', '--seed', '1', '--out', 'o', f'--shard={bad}'])
        assert exit_.value.code == 2
        error = capsys.readouterr().err.splitlines()[-1]
        assert error.startswith(f"run_trials: error: --shard '{bad}': ") and why in error, error
    with pytest.raises(SystemExit) as exit_:
        run_trials.parse_args(['--out', 'o', '--report-only', '--shard', '1/2'])
    assert exit_.value.code == 2 and '--report-only' in capsys.readouterr().err.splitlines()[-1]


def test_seed_text_joins_runs_and_the_docstring_examples_hold():
    assert seed_text([]) == '' and seed_text([4]) == '4' and seed_text([3, 1, 2, 7]) == '1..3, 7'
    result = doctest.testmod(shards)
    assert result.attempted > 0 and result.failed == 0


def _queued(run):
    seeds = []
    while not run.seeds.empty():
        seeds.append(run.seeds.get_nowait())
    return seeds


def test_a_shard_deals_only_its_share_and_its_folder_says_so(tmp_path):
    out = tmp_path / 'shard_2'
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '10', '--seed', '1', '--out', str(out),
                                     '--shard', '2/3', '--launch-arg', 'gui:=false'])
    run = run_trials.Run(args, '/w.yaml')
    assert _queued(run) == [2, 5, 8] and run.planned == 3
    run.finished(TrialRecord(2, True, sim_s=100.0, wall_s=40.0))
    data = json.loads((out / 'results.json').read_text())
    assert data['shard'] == {'index': 2, 'count': 3, 'trials': 10}
    assert (data['first_seed'], data['planned'], data['trials'], data['complete']) == (1, 3, 1, False)
    assert data['launch_args'] == ['gui:=false']
    report = (out / 'report.md').read_text()
    assert '**Shard 2 of 3** of a run of 10 trials from seed 1: only its share, seeds 2, 5, ...' in report
    assert 'Incomplete run: 1 of 3 trials finished.' in report
    # --resume keeps only the trials of this shard's share
    write_results(out / 'results.json', [TrialRecord(2, True), TrialRecord(3, True), TrialRecord(8, False, 'x')],
                  planned=3)
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '10', '--seed', '1', '--out', str(out),
                                     '--shard', '2/3', '--resume'])
    run = run_trials.Run(args, '/w.yaml')
    assert [r.seed for r in run.records] == [2, 8] and _queued(run) == [5]


def test_a_shard_without_seeds_writes_an_empty_complete_run(tmp_path):
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '2', '--seed', '1', '--out', str(tmp_path),
                                     '--shard', '4/4', '--jobs', '2'])
    run = run_trials.Run(args, '/w.yaml')
    assert run.seeds.empty() and run.planned == 0
    data = json.loads((tmp_path / 'results.json').read_text())
    assert (data['trials'], data['planned'], data['complete'], data['per_trial']) == (0, 0, True, [])
    assert (tmp_path / 'report.md').exists()
