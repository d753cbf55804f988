#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Lint as a test: flake8 on every Python file, clang-format --dry-run on every C++ file.

The tools are Debian's (clang-format 14 and flake8 5 on Debian 12, clang-format 19 and flake8 7 on Debian 13): the
code is kept in what both releases' versions accept alike, so that the verdict does not depend on the machine and
lint needs no network. To check a change against the other release's formatter, give its binary, e.g. from PyPI
(`python3 -m venv /tmp/cf && /tmp/cf/bin/pip install clang-format==19.1.7`): `--clang-format /tmp/cf/bin/clang-format`.
One JUnit test case per checked file (--junit FILE); exit status 1 when any file fails.
"""
import argparse
import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

TOP = pathlib.Path(__file__).resolve().parent.parent
SKIP = {'.ws', '.git', 'output', '.build'}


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
    parser.add_argument('--clang-format', default='clang-format', help='the clang-format binary (default: on PATH)')
    parser.add_argument('--flake8', default='/usr/bin/python3 -m flake8', help='the flake8 command')
    args = parser.parse_args()
    flake8 = args.flake8.split()
    cases = []
    try:
        versions = [subprocess.run(cmd + ['--version'], stdout=subprocess.PIPE, text=True).stdout.splitlines()[0]
                    for cmd in ([args.clang_format], flake8)]
        print('lint: ' + '; flake8 '.join(v.strip() for v in versions))
        python, cpp = python_files(), tracked(['*.cpp', '*.h', '*.hpp'])
    except (OSError, IndexError):  # a missing tool is a failing case, not a crash
        cases.append(('tools', TOP / 'tools' / 'lint.py', False,
                      f'cannot run {args.clang_format} or {args.flake8}: run `make deps`\n'))
        python, cpp = [], []
    for path in python:
        ok, out = run(flake8 + ['--config', str(TOP / '.flake8'), str(path)])
        cases.append(('flake8', path, ok, out))
    for path in cpp:
        ok, out = run([args.clang_format, '--dry-run', '--Werror', '--style=file', str(path)])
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
