# SPDX-License-Identifier: BSD-3-Clause
"""localizer_bench --seeds A..B: one line per seed as --seed prints it, then the worst of each headline figure; and
--pad-map M, the same run on a map grown by M metres of unknown cells."""
import json
import pathlib
import subprocess

import pytest

DATA = pathlib.Path(__file__).resolve().parents[1] / 'data' / 'carmen_clean.log'
FIGURES = ['ate_rmse_m', 'max_error_m', 'lost_fraction', 'ms_per_update_mean']


@pytest.fixture
def run(package_binary):
    bench = package_binary('localizer_bench')

    def run_bench(*args):
        return subprocess.run([bench, '--carmen', str(DATA), *args], capture_output=True, text=True, timeout=120)
    return run_bench


def without_timing(line):
    return {k: v for k, v in line.items() if k not in ('ms_per_update_mean', 'us_per_particle_mean', 'wall_s')}


def test_seeds_print_each_seed_as_seed_does_then_the_worst(run, tmp_path):
    many = run('--seeds', '2..4', '--out', str(tmp_path / 'many'))
    assert many.returncode == 0, many.stderr
    lines = [json.loads(x) for x in many.stdout.strip().splitlines()]
    assert len(lines) == 4
    per_seed, summary = lines[:3], lines[3]
    assert [x['seed'] for x in per_seed] == [2, 3, 4]
    assert summary['seeds'] == [2, 3, 4]
    for seed, line in zip([2, 3, 4], per_seed):
        one = run('--seed', str(seed), '--out', str(tmp_path / str(seed)))
        assert one.returncode == 0, one.stderr
        assert without_timing(json.loads(one.stdout.strip().splitlines()[-1])) == without_timing(line)
        assert (tmp_path / 'many' / ('seed_%d' % seed) / 'trajectory.csv').read_text() == \
            (tmp_path / str(seed) / 'trajectory.csv').read_text()
    assert (tmp_path / 'many' / 'reference_map.yaml').exists()
    for name in FIGURES:
        assert [x[name] for x in summary['per_seed']] == [x[name] for x in per_seed]
        worst = max(per_seed, key=lambda x: x[name])
        assert summary['worst'][name] == worst[name]
        assert summary['worst'][name + '_seed'] == worst['seed']


def test_without_seeds_one_line_with_the_default_seed(run):
    one = run()
    assert one.returncode == 0, one.stderr
    lines = one.stdout.strip().splitlines()
    assert len(lines) == 1
    assert json.loads(lines[0])['seed'] == 42


@pytest.mark.parametrize('args', [['--seeds', '4..2'], ['--seeds', '1-5'], ['--seeds', '1..'], ['--seeds', 'a..b'],
                                  ['--seeds', '1..5', '--seed', '3']])
def test_bad_seed_ranges_are_refused(run, args):
    bad = run(*args)
    assert bad.returncode == 2
    assert 'usage' in bad.stderr


def test_a_padded_map_gives_the_same_run_on_more_cells(run, tmp_path):
    plain = run('--seed', '3', '--out', str(tmp_path / 'plain'))
    grown = run('--seed', '3', '--pad-map', '2.5', '--out', str(tmp_path / 'grown'))
    assert plain.returncode == 0 and grown.returncode == 0, plain.stderr + grown.stderr
    a, b = (json.loads(r.stdout.strip().splitlines()[-1]) for r in (plain, grown))
    assert [b['map_cells'][0] - a['map_cells'][0], b['map_cells'][1] - a['map_cells'][1]] == [100, 100]  # 2 x 50
    assert (tmp_path / 'plain' / 'trajectory.csv').read_text() == (tmp_path / 'grown' / 'trajectory.csv').read_text()
    assert a['us_per_particle_mean'] > 0 and b['us_per_particle_mean'] > 0
    bad = [run('--pad-map', v) for v in ('-1', 'x', '2m')]
    assert [r.returncode for r in bad] == [2, 2, 2]
    assert all('--pad-map' in r.stderr for r in bad)
