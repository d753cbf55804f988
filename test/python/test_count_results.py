# SPDX-License-Identifier: BSD-3-Clause
"""tools/count_results.py: the verdict of `make test` counts every case, and never counts a skip as a pass."""
import importlib.util
import pathlib

TOOL = pathlib.Path(__file__).resolve().parents[2] / 'tools' / 'count_results.py'
spec = importlib.util.spec_from_file_location('count_results', TOOL)
count_results = importlib.util.module_from_spec(spec)
spec.loader.exec_module(count_results)


def write(folder, name, body):
    (folder / name).write_text(f'<?xml version="1.0"?>\n<testsuite>{body}</testsuite>\n')


def test_counts_cases_of_every_file_and_fails_on_failure_error_skip(tmp_path, capsys):
    write(tmp_path, 'gtest.xml', '<testcase name="a"/><testcase name="b"><failure message="x"/></testcase>')
    (tmp_path / 'sub').mkdir()
    write(tmp_path / 'sub', 'rostest.xml', '<testcase name="c"><error/></testcase><testcase name="d"/>')
    write(tmp_path, 'pytest.xml', '<testcase name="e"><skipped/></testcase><testcase name="f"/>')
    assert count_results.main(['count', str(tmp_path)]) == 1
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == '3 passed, 3 failed'
    assert any('gtest.xml: .b' in line for line in lines)


def test_all_passing_exits_zero_and_no_tests_is_a_failure(tmp_path, capsys):
    assert count_results.main(['count', str(tmp_path)]) == 1          # nothing ran
    write(tmp_path, 'ok.xml', '<testcase name="a"/>')
    assert count_results.main(['count', str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == '1 passed, 0 failed'


def test_unreadable_file_counts_as_failed(tmp_path, capsys):
    (tmp_path / 'broken.xml').write_text('<testsuite><testcase')
    assert count_results.main(['count', str(tmp_path)]) == 1
    assert capsys.readouterr().out.strip().splitlines()[-1] == '0 passed, 1 failed'
