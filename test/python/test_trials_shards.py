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


# ------------------------------------------------------------------------------------------------ --merge
def _record(seed, folder):
    """A made-up trial of `seed` as a worker reports it, its tracking CSVs written into folder/tracking: seeds
    divisible by 3 fail, seeds divisible by 4 track only the leg to the block, odd ones collide."""
    from alandr.trials.tracking import TrialTracking
    legs = ('TravelToBlock',) if seed % 4 == 0 else ('TravelToBlock', 'TravelToDropoff')
    t = TrialTracking()
    for k, state in enumerate(legs):
        t.start([(0.0, k), (2.0, k)], state, 50.0 * k)
        for i in range(20):
            t.add(50.0 * k + i, (0.1 * i, k + 0.01 * (seed % 5), 0.0))
    t.stop()
    (folder / 'tracking').mkdir(parents=True, exist_ok=True)
    t.write_csv(folder / 'tracking' / f'seed_{seed}.csv')
    t.write_paths(folder / 'tracking' / f'seed_{seed}_paths.csv')
    s = t.summary()
    fail = seed % 3 == 0
    return TrialRecord(seed, not fail, 'Grasp: no blob: not seen around (0.60, -0.20)' if fail else '',
                       task_success=not fail, sim_s=150.0 + 7.3 * seed, wall_s=60.0 + seed / 3.0, setup_wall_s=9.5,
                       collisions=seed % 2, block_distance_m=0.05 if not fail else float('nan'),
                       state_durations={'Initialise': 16.0 + seed, 'TravelToBlock': 11.1, 'Grasp': 30.0 + seed % 4},
                       tracking_mean_m=s['mean_m'], tracking_max_m=s['max_m'], tracking_samples=s['samples'],
                       tracking_legs=t.leg_summaries(), start=[-2.7, -2.0, 0.1 * seed], block=[0.6, -0.2, 0.3],
                       tracking_csv=f'tracking/seed_{seed}.csv')


@pytest.fixture
def fixed_clock(monkeypatch):
    """The same timestamps and run times for every Run (the rest of results.json comes from the trials)."""
    monkeypatch.setattr(run_trials, 'utc_now', lambda: '2027-01-02T03:04:05Z')
    monkeypatch.setattr(run_trials, 'time', type('Clock', (), {'monotonic': staticmethod(lambda: 1000.0)}))


def _run(out, trials, seeds, extra=(), world='/w.yaml', order=None, plots=0):
    """A run_trials Run into out whose trials `seeds` finish in `order` (default: as given), ended as main ends it."""
    _, args = run_trials.parse_args(['--world', 'w', '--trials', str(trials), '--seed', '3', '--out', str(out),
                                     '--plots', str(plots), '--launch-arg', 'gui:=false'] + list(extra))
    run = run_trials.Run(args, world)
    for seed in order or seeds:
        run.finished(_record(seed, out))
    run.write()
    return run


def test_merge_of_shards_writes_what_a_single_run_of_the_seeds_writes(tmp_path, fixed_clock, capsys):
    seeds = list(range(3, 13))                               # --seed 3 --trials 10
    _run(tmp_path / 'single', 10, seeds, ['--jobs', '3'], order=[4, 3, 6, 5, 8, 7, 10, 9, 12, 11], plots=2)
    folders = []
    for k in (1, 2, 3):
        folder = tmp_path / f'shard_{k}'
        share = shard_seeds(3, 10, k, 3)
        _run(folder, 10, share, ['--shard', f'{k}/3', '--jobs', '1'], order=share[::-1], plots=2)
        folders.append(str(folder))
    merged = tmp_path / 'merged'
    assert run_trials.main(['--merge'] + folders[::-1] + ['--out', str(merged), '--plots', '2']) == 1   # 4 failed
    out = capsys.readouterr()
    assert 'WARNING' not in out.err and 'merged 3 shard folder(s)' in out.out
    single = tmp_path / 'single'
    assert (merged / 'results.json').read_text() == (single / 'results.json').read_text()
    data = json.loads((merged / 'results.json').read_text())
    assert [t['seed'] for t in data['per_trial']] == seeds and 'shard' not in data
    assert (data['trials'], data['planned'], data['complete'], data['jobs']) == (10, 10, True, 3)
    assert (merged / 'report.md').read_text() == (single / 'report.md').read_text()
    pngs = sorted(p.name for p in (single / 'plots').glob('*.png'))
    assert len(pngs) == 8 and pngs == sorted(p.name for p in (merged / 'plots').glob('*.png'))
    for name in pngs:
        assert (merged / 'plots' / name).read_bytes() == (single / 'plots' / name).read_bytes()
    for seed in seeds:                                       # the merged folder has every trial's tracking CSVs
        for name in (f'seed_{seed}.csv', f'seed_{seed}_paths.csv'):
            assert (merged / 'tracking' / name).read_bytes() == (single / 'tracking' / name).read_bytes()
    # the last stdout line is the run's figures, as a single run ends
    assert json.loads(out.out.splitlines()[-1])['successes'] == data['successes'] == 6
    # and --report-only on the merged folder keeps it as it is
    assert run_trials.main(['--out', str(merged), '--report-only', '--plots', '2']) == 0
    assert (merged / 'results.json').read_text() == (single / 'results.json').read_text()
    assert (merged / 'report.md').read_text() == (single / 'report.md').read_text()


def test_merge_adds_up_jobs_and_spans_the_shards_times(tmp_path):
    from alandr.trials.shards import merge_shards
    for k, started, updated, wall, jobs, resumed in ((1, '2027-01-02T10:00:00Z', '2027-01-02T12:00:00Z', 7200.0, 2,
                                                      False),
                                                     (2, '2027-01-02T09:00:00Z', '2027-01-02T11:00:00Z', 7300.0, 1,
                                                      True)):
        meta = {'world': '/w.yaml', 'mode': 'slam', 'jobs': jobs, 'first_seed': 1,
                'shard': {'index': k, 'count': 2, 'trials': 2}, 'started_utc': started, 'resumed': resumed,
                'updated_utc': updated, 'run_wall_s': wall}
        write_results(tmp_path / f's{k}' / 'results.json', [TrialRecord(k, True)], planned=1, meta=meta)
    merged = merge_shards([tmp_path / 's1', tmp_path / 's2'])
    assert merged.meta == {'world': '/w.yaml', 'mode': 'slam', 'jobs': 3, 'first_seed': 1,
                           'started_utc': '2027-01-02T09:00:00Z', 'resumed': True,
                           'updated_utc': '2027-01-02T12:00:00Z', 'run_wall_s': 7300.0}
    assert list(merged.meta) == ['world', 'mode', 'jobs', 'first_seed', 'started_utc', 'resumed', 'updated_utc',
                                 'run_wall_s']                 # results.json's order
    assert [r.seed for r in merged.records] == [1, 2] and merged.planned == 2 and merged.missing == []


def _refused(capsys, argv):
    assert run_trials.main(argv) == 2
    return capsys.readouterr().err


@pytest.mark.parametrize('extra, world, named', [
    ([], '/v.yaml', "world '/w.yaml' != '/v.yaml'"),
    (['--mode', 'amcl'], '/w.yaml', "mode 'slam' != 'amcl'"),
    (['--rate', '2'], '/w.yaml', 'rate 3.0 != 2.0'),
    (['--sim-timeout', '600'], '/w.yaml', 'sim_timeout_s 1200.0 != 600.0'),
    (['--restart-per-trial'], '/w.yaml', 'restart_per_trial False != True'),
    (['--launch-arg', 'x:=1'], '/w.yaml', "launch_args ['gui:=false'] != ['gui:=false', 'x:=1']"),
])
def test_merge_refuses_shards_of_different_runs(tmp_path, capsys, extra, world, named):
    _run(tmp_path / 'a', 4, [3], ['--shard', '1/2'])
    _run(tmp_path / 'b', 4, [4], ['--shard', '2/2'] + extra, world=world)
    err = _refused(capsys, ['--merge', str(tmp_path / 'a'), str(tmp_path / 'b'), '--out', str(tmp_path / 'm')])
    assert f'{tmp_path / "a"} and {tmp_path / "b"} are shards of different runs: {named}' in err
    assert not (tmp_path / 'm' / 'results.json').exists()


def test_merge_refuses_other_shard_counts_and_seed_ranges(tmp_path, capsys):
    _run(tmp_path / 'a', 4, [3], ['--shard', '1/2'])
    _run(tmp_path / 'b', 4, [4], ['--shard', '2/3'])
    _run(tmp_path / 'c', 5, [4], ['--shard', '2/2'])
    for other, named in (('b', 'shard count N 2 != 3'), ('c', 'trials T 4 != 5')):
        err = _refused(capsys, ['--merge', str(tmp_path / 'a'), str(tmp_path / other), '--out', str(tmp_path / 'm')])
        assert f'are shards of different runs: {named}' in err


def test_merge_refuses_a_seed_in_two_shards_naming_both_folders(tmp_path, capsys):
    _run(tmp_path / 'first', 4, [3], ['--shard', '1/2'])
    _run(tmp_path / 'again', 4, [3, 5], ['--shard', '1/2'])
    _run(tmp_path / 'two', 4, [4], ['--shard', '2/2'])
    err = _refused(capsys, ['--merge', str(tmp_path / 'first'), str(tmp_path / 'two'), str(tmp_path / 'again'),
                            '--out', str(tmp_path / 'm')])
    assert f'seed 3 is in two shards: {tmp_path / "first"} and {tmp_path / "again"}' in err
    # the same shard twice without a common seed (here: shard 2/2 of 1 trial, which has none)
    _run(tmp_path / 'e1', 1, [], ['--shard', '2/2'])
    _run(tmp_path / 'e2', 1, [], ['--shard', '2/2'])
    err = _refused(capsys, ['--merge', str(tmp_path / 'e1'), str(tmp_path / 'e2'), '--out', str(tmp_path / 'm')])
    assert f'shard 2/2 is given twice: {tmp_path / "e1"} and {tmp_path / "e2"}' in err


def test_merge_refuses_a_seed_outside_its_shards_share(tmp_path, capsys):
    _run(tmp_path / 'a', 4, [3], ['--shard', '1/2'])
    data = json.loads((tmp_path / 'a' / 'results.json').read_text())
    data['per_trial'].append(dict(data['per_trial'][0], seed=4))
    (tmp_path / 'a' / 'results.json').write_text(json.dumps(data))
    err = _refused(capsys, ['--merge', str(tmp_path / 'a'), '--out', str(tmp_path / 'm')])
    assert f"{tmp_path / 'a'}: seed(s) 4 are not of shard 1/2's share of 3..6" in err


def test_merge_refuses_folders_without_a_shards_results(tmp_path, capsys):
    _run(tmp_path / 'a', 4, [3], ['--shard', '1/2'])
    (tmp_path / 'empty').mkdir()
    for folder in (tmp_path / 'empty', tmp_path / 'nowhere'):
        err = _refused(capsys, ['--merge', str(tmp_path / 'a'), str(folder), '--out', str(tmp_path / 'm')])
        assert f'--merge refused: {folder}: no results.json' in err
    _run(tmp_path / 'plain', 4, [4])                        # a run without --shard
    err = _refused(capsys, ['--merge', str(tmp_path / 'a'), str(tmp_path / 'plain'), '--out', str(tmp_path / 'm')])
    assert f'{tmp_path / "plain" / "results.json"}: not a shard\'s results.json' in err
    (tmp_path / 'bad').mkdir()
    (tmp_path / 'bad' / 'results.json').write_text('{"trials": 1')
    err = _refused(capsys, ['--merge', str(tmp_path / 'bad'), '--out', str(tmp_path / 'm')])
    assert 'bad/results.json: not JSON' in err
    err = _refused(capsys, ['--merge', str(tmp_path / 'a'), '--out', str(tmp_path / 'a')])
    assert f'--out {tmp_path / "a"} is the shard folder' in err
    assert not (tmp_path / 'm').exists()
    for other in (['--shard', '1/2'], ['--world', 'w'], ['--trials', '0'], ['--resume'], ['--report-only']):
        with pytest.raises(SystemExit) as exit_:
            run_trials.parse_args(['--merge', str(tmp_path / 'a'), '--out', str(tmp_path / 'm')] + other)
        assert exit_.value.code == 2 and other[0] in capsys.readouterr().err.splitlines()[-1]


def test_merge_names_missing_seeds_and_writes_an_incomplete_run(tmp_path, fixed_clock, capsys):
    _run(tmp_path / 's1', 10, [3, 6], ['--shard', '1/3'])    # its share is 3, 6, 9, 12: stopped after two
    _run(tmp_path / 's3', 10, shard_seeds(3, 10, 3, 3), ['--shard', '3/3'])
    merged = tmp_path / 'm'
    assert run_trials.main(['--merge', str(tmp_path / 's1'), str(tmp_path / 's3'), '--out', str(merged),
                            '--plots', '0']) == 1
    err = capsys.readouterr().err
    assert f'WARNING: shard 1/3 ({tmp_path / "s1"}): 2 of its 4 seeds have no trial: 9, 12' in err
    assert 'WARNING: shard 2/3: no folder given: all its 3 seed(s) 4, 7, ..., 10 (one in 3) are missing' in err
    data = json.loads((merged / 'results.json').read_text())
    assert (data['trials'], data['planned'], data['complete']) == (5, 10, False)
    assert [t['seed'] for t in data['per_trial']] == [3, 5, 6, 8, 11]
    assert 'Incomplete run: 5 of 10 trials finished.' in (merged / 'report.md').read_text()
    # the same as a single run stopped with these five trials done
    _run(tmp_path / 'single', 10, [3, 5, 6, 8, 11], ['--jobs', '2'])
    assert (merged / 'results.json').read_text() == (tmp_path / 'single' / 'results.json').read_text()
