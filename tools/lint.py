#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Lint as a test: flake8 on every Python file, clang-format --dry-run on every C++ file.

Both tools come from the venv that `make deps` fills from tools/lint-requirements.txt (pinned versions: Debian 12
and 13 ship different ones, which format and flag the same code differently). One JUnit test case per checked
file (--junit FILE); exit status 1 when any file fails.
"""
import argparse
import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

TOP = pathlib.Path(__file__).resolve().parent.parent
SKIP = {'.ws', '.git', 'output', '.build'}
VENV = TOP / '.ws' / 'lint-venv'


def tracked(patterns):
    files = []
    for pattern in patterns:
        files += [p for p in TOP.rglob(pattern) if not (SKIP & set(p.relative_to(TOP).parts))
                  and not any(part.startswith('.ws') for part in p.relative_to(TOP).parts)]
    return sorted(set(files))


def python_files():
    files = tracked(['*.py'])
    for script in (TOP / 'scripts').glob('*'):
        if script.is_file() and script.read_text(errors='replace').startswith('#!/usr/bin/python3'):
            files.append(script)
    return sorted(set(files))


def run(cmd):
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc.returncode == 0 and not proc.stdout.strip(), proc.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--junit', help='write a JUnit XML report here')
    args = parser.parse_args()
    cases = []
    missing = [tool for tool in ('flake8', 'clang-format') if not (VENV / 'bin' / tool).exists()]
    if missing:
        cases.append(('tools', VENV, False, f'{", ".join(missing)} missing: run `make deps` '
                      '(tools/install_lint_tools.sh)\n'))
    for path in python_files() if not missing else []:
        ok, out = run([str(VENV / 'bin' / 'flake8'), '--config', str(TOP / '.flake8'), str(path)])
        cases.append(('flake8', path, ok, out))
    for path in tracked(['*.cpp', '*.h', '*.hpp']) if not missing else []:
        ok, out = run([str(VENV / 'bin' / 'clang-format'), '--dry-run', '--Werror', '--style=file', str(path)])
        cases.append(('clang_format', path, ok, out))
    suite = ET.Element('testsuite', name='lint', tests=str(len(cases)),
                       failures=str(sum(not c[2] for c in cases)))
    for tool, path, ok, out in cases:
        case = ET.SubElement(suite, 'testcase', classname=tool, name=str(path.relative_to(TOP)))
        if not ok:
            ET.SubElement(case, 'failure', message=f'{tool} found problems').text = out
            print(f'{tool}: {path.relative_to(TOP)}\n{out}')
    if args.junit:
        ET.ElementTree(suite).write(args.junit, encoding='utf-8', xml_declaration=True)
    bad = sum(not c[2] for c in cases)
    print(f'lint: {len(cases) - bad} files clean, {bad} with problems')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
