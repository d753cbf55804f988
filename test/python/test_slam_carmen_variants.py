# SPDX-License-Identifier: BSD-3-Clause
"""carmen_variants: a log with scans left out keeps the chained odometry of the original across each gap."""
import gzip
import math
import os

import numpy as np
import pytest

from alandr.tools import carmen_to_bag, carmen_variants
from alandr.tools.carmen_to_bag import compose, inverse


def synthetic_log(n_scans=12, seed=3):
    """A CARMEN log as the corrected Radish files are written: after each FLASER an ODOM line reset to the corrected
    pose, then raw odometry (the true motion with a drift) integrated from there up to the next scan."""
    rng = np.random.default_rng(seed)
    lines = ['PARAM robot_frontlaser_offset 0.0 nohost 0', 'ODOM 0 0 0 0 0 0 0.0 host 0.0']
    truth, raw, t = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0
    for _ in range(n_scans):
        for _ in range(3):  # raw odometry lines between two scans
            step = (0.2 + rng.normal(0, 0.02), rng.normal(0, 0.01), 0.1 + rng.normal(0, 0.02))
            truth = compose(truth, (0.2, 0.0, 0.1))
            raw = compose(raw, step)
            t += 0.1
            lines.append('ODOM %.6f %.6f %.6f 0 0 0 %.3f host %.3f' % (*raw, t, t))
        ranges = ' '.join(['2.0'] * 4)
        lines.append('FLASER 4 %s %.6f %.6f %.6f %.6f %.6f %.6f %.3f host %.3f' % (ranges, *truth, *truth, t, t))
        lines.append('ODOM %.6f %.6f %.6f 0 0 0 %.3f host %.3f' % (*truth, t, t))  # reset line
        lines.append('NEFF 15')
        raw = truth
    return lines


def relative_motions(scans, keep):
    odom = [s['odom'] for k, s in enumerate(scans) if keep(k)]
    return [compose(inverse(a), b) for a, b in zip(odom, odom[1:])]


@pytest.mark.parametrize('keep', [lambda k: k % 3 != 2, lambda k: k >= 4, lambda k: k % 2 == 0],
                         ids=['drop3', 'start4', 'every_other'])
def test_left_out_scans_keep_the_chained_odometry_across_the_gap(keep):
    lines = synthetic_log()
    original = carmen_to_bag.read_carmen(lines).scans
    derived = carmen_to_bag.read_carmen(carmen_variants.variant(lines, keep)).scans
    kept = [s for k, s in enumerate(original) if keep(k)]
    assert len(derived) == len(kept)
    assert [s['reference'] for s in derived] == pytest.approx([s['reference'] for s in kept], abs=1e-6)
    want, got = relative_motions(original, keep), relative_motions(derived, lambda k: True)
    assert np.array(got) == pytest.approx(np.array(want), abs=2e-6)
    # The odometry is the raw one, not the corrected pose leaking in at the gaps.
    drift = [math.hypot(s['odom'][0] - s['reference'][0], s['odom'][1] - s['reference'][1]) for s in derived[1:]]
    assert max(drift) > 0.01


def test_main_writes_one_log_per_variant(tmp_path, capsys):
    src = tmp_path / 'tiny.log'
    src.write_text('\n'.join(synthetic_log()) + '\n')
    assert carmen_variants.main([str(src), str(tmp_path / 'out'), '--start', '2', '--drop', '4']) == 0
    paths = capsys.readouterr().out.split()
    assert [os.path.basename(p) for p in paths] == ['tiny-start2.log.gz', 'tiny-drop4.log.gz']
    with gzip.open(paths[1], 'rt') as f:
        assert sum(line.startswith('FLASER') for line in f) == 9
    assert carmen_variants.main([str(src), str(tmp_path / 'out'), '--drop', '1']) == 2
