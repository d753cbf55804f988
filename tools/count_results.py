#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Count the test cases in every JUnit XML file under a folder.

Prints one line per failed case, then "N passed, N failed" as the last line.
Exits 1 when a case failed, when a file cannot be parsed (counted as a failure) or when no test ran at all.
"""
import pathlib
import sys
import xml.etree.ElementTree as ET


def count(folder):
    passed, failed, skipped, failures = 0, 0, 0, []
    for path in sorted(pathlib.Path(folder).rglob('*.xml')):
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as err:
            failed += 1
            failures.append(f'{path.name}: unreadable result file ({err})')
            continue
        for case in root.iter('testcase'):
            name = f"{path.name}: {case.get('classname', '')}.{case.get('name', '')}"
            if case.find('failure') is not None or case.find('error') is not None:
                failed += 1
                failures.append(name)
            elif case.find('skipped') is not None:
                skipped += 1
                failures.append(name + ' (skipped)')
            else:
                passed += 1
    return passed, failed, skipped, failures


def main(argv):
    passed, failed, skipped, failures = count(argv[1])
    for line in failures:
        print('FAILED ' + line)
    # A skipped test is a test that did not pass: count it as failed, never as passed.
    failed += skipped
    print(f'{passed} passed, {failed} failed')
    return 1 if failed or passed == 0 else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
