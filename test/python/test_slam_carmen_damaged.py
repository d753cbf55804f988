# SPDX-License-Identifier: BSD-3-Clause
"""Damaged CARMEN logs (issue 16): carmen_to_bag's reader skips, names and counts every line that breaks the reader
rules (include/alandr/io/carmen.h), keeps NaN ranges as no-returns and the lines of a cut .gz, and accepts the same
scans with the same skip counts as the C++ reader (carmen_test.cpp asserts the same on these fixtures; the last tests
run slam_bench on them)."""
import csv
import gzip
import json
import math
import os
import pathlib
import re
import subprocess

import pytest

from alandr.tools import carmen_to_bag
from alandr.tools.carmen_to_bag import read_carmen, read_carmen_file

DATA = pathlib.Path(__file__).resolve().parents[1] / 'data'
CLEAN, DAMAGED = DATA / 'carmen_clean.log', DATA / 'carmen_damaged.log'
GOOD_SCAN = 'FLASER 3 1 2 3 5 6 0.5 5 6 0.5 7.0 h 7.0'


def read(*lines):
    return read_carmen(list(lines), 't.log')


def warned(log, text):
    return any(text in w for w in log.warnings)


def test_one_range_too_many_or_too_few_is_skipped_not_shifted():
    # Read naively, the line with a range too many would have the odometry heading 0.5 as its timestamp.
    log = read(GOOD_SCAN, 'FLASER 3 1 2 3 4 5 6 0.5 5 6 0.5 8.0 h 8.0', 'FLASER 3 1 2 5 6 0.5 5 6 0.5 9.0 h 9.0',
               GOOD_SCAN)
    assert [s['t'] for s in log.scans] == [7.0, 7.0]
    assert log.skipped['field_count'] == 2 and log.skipped_total == 2
    assert warned(log, 't.log:2: FLASER declares 3 ranges, so 14 fields, but has 15'), log.warnings
    assert warned(log, 't.log:3: FLASER declares 3 ranges, so 14 fields, but has 13'), log.warnings


def test_bad_number_and_bad_beam_count_are_named_not_fatal():
    log = read(GOOD_SCAN, 'FLASER 3 1 2.O 3 5 6 0.5 5 6 0.5 8.0 h 8.0', 'FLASER 3 1 2 3 5 6 0.5 5 6 0.5 8.0x h 8.0',
               'FLASER 3.0 1 2 3 5 6 0.5 5 6 0.5 8 h 8', 'FLASER 0 5 6 0.5 5 6 0.5 8 h 8',
               'PARAM robot_frontlaser_offset 0.1cm')
    assert len(log.scans) == 1
    assert (log.skipped['bad_number'], log.skipped['bad_beam_count']) == (3, 2)
    assert log.offset == 0.0
    assert warned(log, "t.log:2: range 2 is not a number: '2.O'"), log.warnings
    assert warned(log, "t.log:3: ipc_timestamp is not a number: '8.0x'"), log.warnings
    assert warned(log, "t.log:4: FLASER beam count is not a whole number from 1 to 100000: '3.0'"), log.warnings
    assert warned(log, "t.log:6: robot_frontlaser_offset is not a number: '0.1cm'"), log.warnings


def test_nan_range_is_a_no_return_and_the_scan_is_kept():
    log = read('FLASER 3 1 nan 3 5 6 0.5 5 6 0.5 7.0 h 7.0', 'FLASER 3 NaN 2 inf 5 6 0.5 5 6 0.5 8 h 8')
    assert len(log.scans) == 2 and log.skipped_total == 0
    assert log.nan_ranges == 2
    assert log.scans[0]['ranges'] == [1.0, math.inf, 3.0]  # +inf: no return (REP 117), >= 50 m like 81.9
    assert log.scans[1]['ranges'] == [math.inf, 2.0, math.inf]


def test_non_finite_reference_pose_or_timestamp_is_skipped_not_a_math_domain_error():
    log = read(GOOD_SCAN, 'FLASER 3 1 2 3 5 6 inf 5 6 0.5 8 h 8', 'FLASER 3 1 2 3 nan 6 0.5 5 6 0.5 8 h 8',
               'FLASER 3 1 2 3 5 6 0.5 5 6 0.5 -inf h 8', 'ODOM 1 inf 0 0 0 0 1 h 1', GOOD_SCAN)
    assert len(log.scans) == 2
    assert log.skipped['non_finite'] == 4
    assert warned(log, "t.log:2: reference theta is not finite: 'inf'"), log.warnings
    assert warned(log, "t.log:5: ODOM y is not finite: 'inf'"), log.warnings


def test_odom_with_a_missing_field_is_skipped():
    log = read('ODOM 1 0 0 0 0 0 0 h 0', 'ODOM 2 0 0 0 0 1 h 1', GOOD_SCAN)
    assert log.skipped['field_count'] == 1
    assert log.scans[0]['odom'] == pytest.approx((1.0, 0.0, 0.0))
    assert warned(log, 't.log:2: ODOM has 9 fields, 10 expected'), log.warnings


def test_warnings_are_capped_but_the_totals_by_reason_are_not():
    log = read(GOOD_SCAN, *['ODOM 1 2'] * 30)
    assert log.skipped['field_count'] == 30
    assert len(log.warnings) == 20 and log.warnings_not_kept == 10
    assert log.summary() == 'read 1 scans; skipped 30 lines: field_count 30; 10 more warnings not shown'


def test_damaged_fixture_same_scans_and_odometry_as_the_clean_log_minus_the_damaged_ones():
    clean, log = read_carmen_file(str(CLEAN)), read_carmen_file(str(DAMAGED))
    assert len(clean.scans) == 12 and clean.skipped_total == 0
    kept = [0, 1, 3, 6, 8, 10, 11]
    assert [s['t'] for s in log.scans] == [clean.scans[k]['t'] for k in kept]
    for s, k in zip(log.scans, kept):
        assert s['reference'] == clean.scans[k]['reference']
        # the odometry across a skipped scan or a skipped reset line is the raw one, as in the clean log
        assert s['odom'] == pytest.approx(clean.scans[k]['odom'], abs=2e-6), k
        assert s['ranges'] == clean.scans[k]['ranges'] or k == 6
    assert log.scans[3]['ranges'][1] == math.inf and log.nan_ranges == 1
    assert log.skipped == {'field_count': 4, 'bad_beam_count': 1, 'bad_number': 1, 'non_finite': 1,
                           'truncated_file': 0}
    assert log.skipped_total == 7
    for n in (20, 32, 38, 50, 54, 57, 62):
        assert warned(log, ':%d: ' % n), (n, log.warnings)


def cut_gzip(dst, fraction):
    """CLEAN gzip-compressed, keeping only the first fraction of the compressed bytes."""
    data = gzip.compress(CLEAN.read_bytes())
    dst.write_bytes(data[:int(len(data) * fraction)])
    return str(dst)


def test_truncated_gzip_keeps_what_was_read_and_names_the_file_and_line(tmp_path):
    path = cut_gzip(tmp_path / 'cut.log.gz', 0.6)
    log, clean = read_carmen_file(path), read_carmen_file(str(CLEAN))
    assert 2 < len(log.scans) < len(clean.scans)
    assert [s['t'] for s in log.scans] == [s['t'] for s in clean.scans[:len(log.scans)]]
    assert log.truncated and log.skipped['truncated_file'] == 1
    assert warned(log, path + ': the gzip data ends early or is damaged'), log.warnings
    assert 'line ' in log.warnings[-1]


def test_truncated_gzip_with_nothing_usable_is_refused_saying_why(tmp_path):
    path = cut_gzip(tmp_path / 'cut.log.gz', 0.15)
    with pytest.raises(ValueError, match='no FLASER records in .*cut.log.gz.*gzip data ends early'):
        read_carmen_file(path)


def test_main_on_damaged_inputs_exits_nonzero_only_when_nothing_is_usable(tmp_path, capsys):
    bag = str(tmp_path / 'out.bag')
    assert carmen_to_bag.main(['carmen_to_bag', cut_gzip(tmp_path / 'cut.log.gz', 0.6), bag]) == 0
    out = capsys.readouterr()
    assert 'the gzip data ends early' in out.err and 'truncated_file 1' in out.err, out.err
    assert os.path.getsize(bag) > 0
    assert carmen_to_bag.main(['carmen_to_bag', str(DAMAGED), bag]) == 0
    assert "carmen_damaged.log:50: reference theta is not finite: 'inf'" in capsys.readouterr().err
    assert carmen_to_bag.main(['carmen_to_bag', cut_gzip(tmp_path / 'early.log.gz', 0.15), bag]) == 1
    assert 'no FLASER records' in capsys.readouterr().err


@pytest.mark.parametrize('name', ['damaged', 'cut_gzip'])
def test_both_readers_accept_the_same_scans_and_count_the_same_skipped_lines(name, tmp_path, package_binary):
    path = str(DAMAGED) if name == 'damaged' else cut_gzip(tmp_path / 'cut.log.gz', 0.6)
    run = subprocess.run([package_binary('slam_bench'), '--carmen', path, '--out', str(tmp_path / 'out')],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    bench = json.loads(run.stdout.strip().splitlines()[-1])
    log = read_carmen_file(path)
    assert bench['scans'] == len(log.scans)
    assert bench['skipped_lines'] == log.skipped and bench['skipped_lines_total'] == log.skipped_total
    with open(tmp_path / 'out' / 'trajectory.csv') as f:
        assert [row['t'] for row in csv.DictReader(f)] == ['%.6f' % s['t'] for s in log.scans]
    assert log.summary() in run.stderr
    library_message = re.compile(r' \((zlib|gzip): [^)]*\)')  # zlib's and Python's words for the same cut
    for w in log.warnings:
        assert library_message.sub('', w) in library_message.sub('', run.stderr)
