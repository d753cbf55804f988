# SPDX-License-Identifier: BSD-3-Clause
"""alandr.tools.run_trials and alandr.trials.processes without a master: arguments, master ports held until the
master is up, that a process tree (children in their own sessions, as roslaunch starts its nodes) is stopped
completely, --report-only and the live run choosing the same figures, --resume."""
import json
import socket
import subprocess
import sys
import threading
import time
import xmlrpc.client

import pytest

from alandr.tools import run_trials
from alandr.trials import processes


def test_arguments_and_defaults():
    _, a = run_trials.parse_args(['--world', 'worlds/scene1.yaml', '--trials', '3', '--seed', '1', '--out', 'o'])
    assert (a.jobs, a.mode, a.rate, a.sim_timeout) == (1, 'slam', 3.0, 1200.0)
    assert a.wall_timeout == pytest.approx(2.5 * 1200.0 / 3.0 + 300.0)
    for bad in (['--jobs', '0'], ['--rate', '0'], ['--mode', 'gps'], ['--launch-arg', 'gui=true']):
        with pytest.raises(SystemExit):
            run_trials.parse_args(['--world', 'w', '--trials', '1', '--seed', '1', '--out', 'o'] + bad)


def test_bad_trials_and_seed_are_named_as_such(capsys):
    for bad, named in ((['--trials', '0', '--seed', '1'], '--trials must be at least 1, got 0'),
                       (['--trials', '3', '--seed', '-1'], '--seed must be >= 0, got -1')):
        with pytest.raises(SystemExit) as exit_:
            run_trials.parse_args(['--world', 'w', '--out', 'o'] + bad)
        assert exit_.value.code == 2
        error = capsys.readouterr().err.splitlines()[-1]
        assert error == f'run_trials: error: {named}'        # was "--resume: --trials must be ..." from Run


def test_kill_tree_stops_children_in_their_own_sessions(tmp_path):
    pidfile = tmp_path / 'pids'
    # a parent that starts two sleeping children with setsid (like roslaunch's nodes) and ignores SIGINT
    code = ('import os, signal, subprocess, sys, time\n'
            'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
            'kids = [subprocess.Popen(["sleep", "60"], start_new_session=True) for _ in range(2)]\n'
            f'open({str(pidfile)!r}, "w").write(" ".join(str(k.pid) for k in kids))\n'
            'time.sleep(60)\n')
    proc = subprocess.Popen([sys.executable, '-c', code])
    deadline = time.monotonic() + 20.0
    while not (pidfile.exists() and len(pidfile.read_text().split()) == 2) and time.monotonic() < deadline:
        time.sleep(0.05)
    kids = [int(p) for p in pidfile.read_text().split()]
    assert set(kids) <= set(processes.descendants(proc.pid))
    processes.kill_tree(proc, grace_s=0.5)
    assert proc.poll() is not None
    for pid in kids:
        gone = time.monotonic() + 5.0
        while processes.alive(pid) and time.monotonic() < gone:
            time.sleep(0.05)
        assert not processes.alive(pid), f'child {pid} survived'


def test_a_reserved_port_is_taken_by_no_one_but_a_master():
    import rosgraph.xmlrpc
    with processes.PortReservation() as held:
        plain = socket.socket()                 # another picker that got the number: a plain bind fails
        with pytest.raises(OSError):
            plain.bind(('127.0.0.1', held.port))
        plain.close()
        others = [processes.PortReservation() for _ in range(200)]     # port-0 binds never get it
        assert held.port not in {r.port for r in others}
        for r in others:
            r.release()
        # rosmaster's XML-RPC server class (SO_REUSEADDR) binds and serves on it while it is held
        server = rosgraph.xmlrpc.ThreadingXMLRPCServer(('127.0.0.1', held.port))
        server.register_function(lambda: [1, 'pid', 42], 'getPid')
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            assert xmlrpc.client.ServerProxy(f'http://127.0.0.1:{held.port}').getPid() == [1, 'pid', 42]
        finally:
            server.shutdown()
            server.server_close()


def test_job_holds_the_master_port_until_the_worker_reports(tmp_path, monkeypatch):
    """The race of issue 15: the port chosen for a job's master was free again (closed) until roslaunch bound it, so
    a second job, or any node's ephemeral port, could take it. A stand-in worker binds the port plainly, as any
    competitor would, and says READY only when that fails."""
    code = ('import json, socket, sys\n'
            'port = json.loads(sys.argv[1])["port"]\n'
            's = socket.socket()\n'
            'try:\n'
            '    s.bind(("127.0.0.1", port))\n'
            '    print("@@ERROR port %d was free for anyone" % port, flush=True)\n'
            'except OSError:\n'
            '    print("@@READY", flush=True)\n'
            'sys.stdin.readline()\n')

    def stand_in(self, cfg):
        return [sys.executable, '-c', code, json.dumps(cfg)]

    monkeypatch.setattr(run_trials.Job, 'worker_command', stand_in)
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '1', '--seed', '1', '--out', str(tmp_path)])
    job = run_trials.Job(run_trials.Run(args, '/w.yaml'), 0)
    try:
        assert job.start_worker() == ('READY', '')
        s = socket.socket()                     # released once the worker is up: the master holds it from there
        s.bind(('127.0.0.1', job.port))
        s.close()
    finally:
        job.stop_worker()


def test_report_only_rewrites_report_and_plots_from_results(tmp_path):
    from alandr.trials.results import TrialRecord, write_results
    from alandr.trials.tracking import TrialTracking
    (tmp_path / 'tracking').mkdir()
    records = []
    for seed, legs in ((1, ('TravelToBlock',)), (2, ('TravelToBlock', 'TravelToDropoff'))):
        t = TrialTracking()
        for k, state in enumerate(legs):
            t.start([(0.0, k), (2.0, k)], state, 50.0 * k)
            for i in range(20):
                t.add(50.0 * k + i, (0.1 * i, k + 0.01, 0.0))
        t.write_csv(tmp_path / 'tracking' / f'seed_{seed}.csv')
        records.append(TrialRecord(seed, seed == 2, '' if seed == 2 else 'Grasp: no blob', sim_s=100.0, wall_s=40.0,
                                   tracking_legs=t.leg_summaries(), tracking_csv=f'tracking/seed_{seed}.csv'))
    write_results(tmp_path / 'results.json', records, planned=3, meta={'world': 'w.yaml', 'rate': 2.0})
    assert run_trials.main(['--out', str(tmp_path), '--report-only', '--plots', '2']) == 0
    text = (tmp_path / 'report.md').read_text()
    assert '| 2 | 1 | 50.0 |' in text and 'Incomplete run: 2 of 3' in text
    # the trial with both legs first (4 figures), then the other one (to the block only: 2 figures)
    names = sorted(p.name for p in (tmp_path / 'plots').glob('*.png'))
    assert names == ['seed_1_fig17.png', 'seed_1_fig19.png', 'seed_2_fig17.png', 'seed_2_fig18.png',
                     'seed_2_fig19.png', 'seed_2_fig20.png']
    assert '![plots/seed_2_fig18.png](plots/seed_2_fig18.png)' in text
    assert run_trials.main(['--out', str(tmp_path / 'nothing'), '--report-only']) == 2
    # the live run after each trial chooses the same: seed 1 (one leg) while it is alone, then seed 2 first
    report_only_text = text
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '3', '--seed', '1', '--out', str(tmp_path),
                                     '--plots', '1'])
    run = run_trials.Run(args, '/w.yaml')
    for p in (tmp_path / 'plots').glob('*.png'):
        p.unlink()
    run.finished(records[0])
    assert sorted(p.name for p in (tmp_path / 'plots').glob('*.png')) == ['seed_1_fig17.png', 'seed_1_fig19.png']
    run.finished(records[1])
    assert sorted(p.name for p in (tmp_path / 'plots').glob('*.png')) == [
        'seed_2_fig17.png', 'seed_2_fig18.png', 'seed_2_fig19.png', 'seed_2_fig20.png']
    run.args.plots = 2
    run.write()
    live = (tmp_path / 'report.md').read_text()
    figures = [line for line in live.splitlines() if line.startswith('![')]
    assert figures == [line for line in report_only_text.splitlines() if line.startswith('![')]


def test_resume_keeps_finished_trials_and_deals_only_the_missing_seeds(tmp_path):
    from alandr.trials.results import TrialRecord, load_results, write_results
    write_results(tmp_path / 'results.json', [TrialRecord(2, True, sim_s=100.0), TrialRecord(9, False, 'x')],
                  planned=4)
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '4', '--seed', '1', '--out', str(tmp_path),
                                     '--resume'])
    run = run_trials.Run(args, '/w.yaml')
    seeds = []
    while not run.seeds.empty():
        seeds.append(run.seeds.get_nowait())
    assert seeds == [1, 3, 4]
    data, records = load_results(tmp_path / 'results.json')
    assert [r.seed for r in records] == [2]          # seed 9 is not one of this run's seeds
    assert data['resumed'] is True and data['planned'] == 4
    _, args = run_trials.parse_args(['--world', 'w', '--trials', '2', '--seed', '1', '--out', str(tmp_path)])
    run = run_trials.Run(args, '/w.yaml')             # without --resume: a new run
    assert run.seeds.qsize() == 2 and run.records == []
