# SPDX-License-Identifier: BSD-3-Clause
"""run_trials: N randomised deliveries (the report's Table 1 experiment, bigger) on J parallel stacks.

    rosrun alandr run_trials --world W --trials N --seed S --out DIR [--mode slam|amcl] [--jobs J] [--rate R]
                             [--sim-timeout 1200] [--wall-timeout S] [--restart-per-trial] [--plots 2]
    rosrun alandr run_trials --out DIR --report-only      # rewrite report.md and the plots from DIR/results.json
    rosrun alandr run_trials ... --resume                 # keep DIR/results.json's trials, run the missing seeds
    rosrun alandr run_trials ... --shard K/N --out DIR_K  # on machine K of N: only shard K's share of the seeds
    rosrun alandr run_trials --merge DIR_1 ... DIR_N --out DIR   # the run's results.json, report.md from the shards

This is the orchestrator: arguments, jobs, worker processes, results. Each job is one stack, `roslaunch alandr
deliver.launch auto_start:=false rate:=R mode:=M world:=W` on its own free master port (held until the worker says
the stack is up, alandr.trials.processes.PortReservation), driven by a worker process (alandr.nodes.trial_worker,
ROS_MASTER_URI set to that port; it runs the trials, see there) over the line protocol of alandr.trials.processes.
Seeds S..S+N-1 (with --shard K/N only shard K's share of them, alandr.trials.shards) are dealt out to the jobs as
they become free. A stack that fails to start, hangs (clock stopped, a service does not answer, no result within the
wall timeout) or dies is killed, the trial is recorded as failed with the reason, and a new stack takes the next seed.

Output: one progress line per finished trial on stdout; DIR/results.json and DIR/report.md rewritten after every
trial (alandr.trials.results / report); DIR/tracking/seed_<s>.csv (+ _paths.csv) per trial; the report's Figures
17-20 as DIR/plots/seed_<s>_fig17..20.png for --plots trials (alandr.trials.report.plot_choice, the same for
--report-only);
DIR/logs/ the stacks' and workers' output. Exit status 0 when every trial succeeded, 1 otherwise, 2 bad arguments,
130 when stopped by SIGINT/SIGTERM (results so far are kept). --merge: the same files (tracking CSVs copied from the
shards, no logs) and exit status as the single run of those seeds; 2 when the folders are refused.
"""
import argparse
import datetime
import json
import math
import os
import pathlib
import queue
import signal
import socket
import subprocess
import sys
import threading
import time

from alandr.trials.processes import PROTOCOL_PREFIX, PortReservation, kill_tree
from alandr.trials.report import write_report
from alandr.trials.results import RUN_KEYS, TrialRecord, failed_record, load_results, trial_seeds, write_results
from alandr.trials.shards import copy_tracking, merge_shards, parse_shard, shard_seeds

WORKER_MODULE = 'alandr.nodes.trial_worker'     # run as a program: tools do not import nodes


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog='run_trials', description=__doc__.splitlines()[0])
    p.add_argument('--world', help='world file (absolute, or relative to the package)')
    p.add_argument('--trials', type=int, help='number of trials N')
    p.add_argument('--seed', type=int, help='first seed S (trials use S..S+N-1)')
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--resume', action='store_true',
                   help='keep the trials of an existing DIR/results.json and run only the seeds it lacks')
    p.add_argument('--shard', metavar='K/N',
                   help='run only shard K of N (1 <= K <= N) of the seeds, into its own --out: round-robin, seed '
                        'S+i is shard (i mod N)+1\'s, so shards 1..N partition the seeds exactly (and a seed\'s '
                        'shard does not change with --trials); shards K > --trials have none')
    p.add_argument('--merge', nargs='+', metavar='DIR',
                   help='no trials: write --out\'s results.json, report.md and plots from the --shard folders DIR ... '
                        'of one run, as a single run of its seeds would have; seeds no folder has are named (warning) '
                        'and the run is incomplete; refused: shards of different runs, a seed or shard in two '
                        'folders, a folder without a shard\'s results.json')
    p.add_argument('--report-only', action='store_true',
                   help='no trials: rewrite DIR/report.md and the plots from DIR/results.json and DIR/tracking/')
    p.add_argument('--mode', default='slam', choices=('slam', 'amcl'), help='deliver.launch mode (default slam)')
    p.add_argument('--jobs', type=int, default=1, help='parallel stacks, each on its own master port (default 1)')
    p.add_argument('--rate', type=float, default=3.0, help='real-time factor of each stack (default 3)')
    p.add_argument('--sim-timeout', type=float, default=1200.0, help='s of sim time a delivery may take (1200)')
    p.add_argument('--wall-timeout', type=float, default=None,
                   help='wall s a trial may take (default 2.5 x sim-timeout / rate + 300)')
    p.add_argument('--startup-timeout', type=float, default=300.0, help='wall s for a stack to come up (300)')
    p.add_argument('--restart-per-trial', action='store_true', help='a fresh stack for every trial')
    p.add_argument('--plots', type=int, default=2, help='trials to draw the Figures 17-20 for (default 2)')
    p.add_argument('--launch-arg', action='append', default=[], metavar='NAME:=VALUE',
                   help='extra deliver.launch arg (repeatable)')
    args = p.parse_args(argv)
    if args.merge:
        given = [f'--{n.replace("_", "-")}' for n in ('world', 'trials', 'seed', 'shard', 'resume', 'report_only')
                 if getattr(args, n) is not None and getattr(args, n) is not False]
        if given:
            p.error(f'--merge takes the run\'s world, seeds and settings from the shards\' results.json; it runs '
                    f'nothing: drop {", ".join(given)}')
    elif not args.report_only:
        missing = [f'--{n}' for n in ('world', 'trials', 'seed') if getattr(args, n) is None]
        if missing:
            p.error(f'the following arguments are required: {", ".join(missing)}')
        try:
            trial_seeds(args.seed, args.trials)
        except ValueError as err:
            p.error(str(err))
    if args.shard is not None:
        if args.report_only:
            p.error('--shard runs trials; --report-only rewrites DIR\'s report from its results.json (which knows its '
                    'shard): give one of them')
        try:
            args.shard = parse_shard(args.shard)
        except ValueError as err:
            p.error(f'--shard {args.shard!r}: {err}')
    if args.jobs < 1:
        p.error(f'--jobs must be at least 1, got {args.jobs}')
    if not args.rate > 0:
        p.error(f'--rate must be > 0 (the stacks need a real-time factor they can keep), got {args.rate}')
    if not args.sim_timeout > 0:
        p.error(f'--sim-timeout must be > 0, got {args.sim_timeout}')
    for a in args.launch_arg:
        if ':=' not in a:
            p.error(f'--launch-arg {a!r}: expected NAME:=VALUE')
    if args.wall_timeout is None:
        args.wall_timeout = 2.5 * args.sim_timeout / args.rate + 300.0
    return p, args


def free_port():
    """A port that was free a moment ago (racy: anything may bind it before you do; deliver_report uses it). For a
    master port use PortReservation, held until the master is up."""
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def utc_now():
    return datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')


# ------------------------------------------------------------------------------------------------ orchestrator
class Run:
    """The shared state of a run: seeds to deal, finished records, the output files."""

    def __init__(self, args, world_path):
        self.args, self.world_path = args, world_path
        self.out = pathlib.Path(args.out).resolve()
        for sub in ('logs', 'tracking', 'plots'):
            (self.out / sub).mkdir(parents=True, exist_ok=True)
        if args.shard:
            wanted = shard_seeds(args.seed, args.trials, *args.shard)
        else:
            wanted = trial_seeds(args.seed, args.trials)
        self.planned = len(wanted)
        self.records = []
        if args.resume and (self.out / 'results.json').exists():
            _, done = load_results(self.out / 'results.json')     # ValueError names the file
            self.records = [r for r in done if r.seed in set(wanted)]
        self.seeds = queue.Queue()
        finished = {r.seed for r in self.records}
        for s in wanted:
            if s not in finished:
                self.seeds.put(s)
        self.lock = threading.Lock()
        self.stop = threading.Event()
        shard = {'index': args.shard[0], 'count': args.shard[1], 'trials': args.trials} if args.shard else None
        meta = {'world': world_path, 'mode': args.mode, 'rate': args.rate, 'jobs': args.jobs, 'first_seed': args.seed,
                'launch_args': list(args.launch_arg), 'sim_timeout_s': args.sim_timeout,
                'wall_timeout_s': args.wall_timeout, 'restart_per_trial': args.restart_per_trial, 'shard': shard,
                'started_utc': utc_now(), 'resumed': bool(self.records)}
        self.meta = {k: meta[k] for k in RUN_KEYS if meta.get(k) is not None}
        self.t0 = time.monotonic()
        self.write()

    def write(self):
        meta = dict(self.meta, updated_utc=utc_now(), run_wall_s=round(time.monotonic() - self.t0, 1))
        summary = write_results(self.out / 'results.json', self.records, self.planned, meta)
        write_report(self.out, summary, self.records, self.args.plots, log=_log)
        return summary

    def finished(self, record):
        with self.lock:
            self.records.append(record)
            n, ok = len(self.records), sum(r.success for r in self.records)
            self.write()
        verdict = 'success' if record.success else f'FAILED ({record.reason})'
        print(f'run_trials: trial {n}/{self.planned} seed {record.seed}: {verdict}; '
              f'sim {_fmt(record.sim_s)} s, wall {_fmt(record.wall_s)} s [job {record.job}]; '
              f'{ok}/{n} successes', flush=True)


def _log(text):
    print(f'run_trials: {text}', flush=True)


def _fmt(v):
    return '-' if v is None or (isinstance(v, float) and not math.isfinite(v)) else f'{v:.1f}'


class Job(threading.Thread):
    """One stack at a time, driven by a worker process; takes seeds from the run until there are none."""

    def __init__(self, run, index):
        super().__init__(name=f'job{index}', daemon=True)
        self.run_, self.index = run, index
        self.proc, self.lines, self.stacks, self.port = None, None, 0, None

    def log(self, text):
        print(f'run_trials: [job {self.index}] {text}', flush=True)

    def start_worker(self):
        """Start a worker on a reserved port; the worker's first protocol message (see expect)."""
        with PortReservation() as reservation:      # held until the stack is up (its master listens) or failed
            return self._start_worker(reservation.port)

    def _start_worker(self, port):
        args = self.run_.args
        tag = f'job{self.index}_stack{self.stacks}'
        self.stacks += 1
        cfg = {'port': port, 'world': self.run_.world_path, 'mode': args.mode, 'rate': args.rate,
               'sim_timeout': args.sim_timeout, 'wall_timeout': args.wall_timeout,
               'startup_timeout': args.startup_timeout, 'launch_args': args.launch_arg,
               'stack_log': str(self.run_.out / 'logs' / f'{tag}_roslaunch.log'),
               'worker_log': str(self.run_.out / 'logs' / f'{tag}_worker.log'),
               'tracking_dir': str(self.run_.out / 'tracking'), 'out': str(self.run_.out)}
        env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_HOSTNAME='127.0.0.1')
        env.pop('ROS_IP', None)
        self.port = port
        self.proc = subprocess.Popen(self.worker_command(cfg), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     env=env, text=True, bufsize=1, start_new_session=True)
        self.lines = queue.Queue()
        threading.Thread(target=self._read, args=(self.proc, self.lines), daemon=True).start()
        self.log(f'stack {tag} on port {port} (worker pid {self.proc.pid})')
        return self.expect('READY', args.startup_timeout + 60.0)

    @staticmethod
    def worker_command(cfg):
        return [sys.executable, '-m', WORKER_MODULE, json.dumps(cfg)]

    @staticmethod
    def _read(proc, lines):
        for line in proc.stdout:
            if line.startswith(PROTOCOL_PREFIX):
                lines.put(line[len(PROTOCOL_PREFIX):].rstrip('\n'))
        lines.put(None)

    def expect(self, what, timeout_s):
        """The worker's next protocol message ('READY', 'RESULT {...}', 'ERROR text') or ('ERROR', why)."""
        deadline = time.monotonic() + timeout_s
        while not self.run_.stop.is_set():
            try:
                line = self.lines.get(timeout=min(1.0, max(0.01, deadline - time.monotonic())))
            except queue.Empty:
                if time.monotonic() >= deadline:
                    return 'ERROR', f'stack: no {what} within {timeout_s:.0f} s wall (hung)'
                continue
            if line is None:
                self.proc.wait()
                return 'ERROR', f'stack: worker exited with status {self.proc.returncode} before {what}'
            kind, _, rest = line.partition(' ')
            return kind, rest
        return 'ERROR', 'stopped'

    def stop_worker(self):
        if self.proc is not None:
            try:
                self.proc.stdin.write('quit\n')
                self.proc.stdin.flush()
            except (OSError, ValueError):
                pass
            kill_tree(self.proc, signal.SIGTERM, grace_s=40.0)
        self.proc = None

    def run(self):
        try:
            self._loop()
        finally:
            self.stop_worker()

    def _loop(self):
        run, args = self.run_, self.run_.args
        while not run.stop.is_set():
            try:
                seed = run.seeds.get_nowait()
            except queue.Empty:
                return
            if self.proc is None:
                why = ''
                for _ in range(2):          # a stack that does not come up gets one more try before the seed fails
                    kind, why = self.start_worker()
                    if kind == 'READY':
                        break
                    self.log(f'stack did not come up: {why}')
                    self.stop_worker()
                if self.proc is None:
                    if run.stop.is_set():
                        return
                    run.finished(failed_record(seed, f'stack: did not start: {why}', job=self.index,
                                               stack=self.stacks - 1))
                    continue
            t_wall = time.monotonic()
            try:
                self.proc.stdin.write(f'{seed}\n')
                self.proc.stdin.flush()
                kind, rest = self.expect('result', args.wall_timeout + 120.0)
            except (OSError, ValueError) as err:
                kind, rest = 'ERROR', f'stack: worker gone ({err})'
            if run.stop.is_set():
                return
            restart = args.restart_per_trial
            if kind == 'RESULT':
                data = json.loads(rest)
                restart = restart or data.pop('restart', False)
                record = TrialRecord.from_dict(data)
            else:
                record = failed_record(seed, rest if kind == 'ERROR' else f'stack: unexpected {kind} {rest}',
                                       wall_s=time.monotonic() - t_wall)
                restart = True
            record.job, record.stack = self.index, self.stacks - 1
            run.finished(record)
            if restart:
                self.stop_worker()


def report_only(args):
    """Rewrite report.md (and the plots) of a finished or stopped run from its results.json."""
    out = pathlib.Path(args.out).resolve()
    try:
        data, records = load_results(out / 'results.json')
    except (OSError, ValueError) as err:
        print(f'run_trials: {err}', file=sys.stderr)
        return 2
    meta = {k: data[k] for k in RUN_KEYS if k in data}
    planned = data.get('planned', len(records))
    summary = write_results(out / 'results.json', records, planned, meta)
    written = write_report(out, summary, records, args.plots, redraw=True,
                           log=lambda text: print(f'run_trials: {text}', file=sys.stderr))
    print(f'run_trials: wrote {out / "report.md"} ({summary["trials"]} trials, {summary["successes"]} successes) '
          f'and {len(written)} plots', flush=True)
    return 0


def merge(args):
    """The run's results.json, report.md and plots in --out from its shards' folders (alandr.trials.shards)."""
    out = pathlib.Path(args.out).resolve()
    try:
        merged = merge_shards(args.merge, out)
    except (OSError, ValueError) as err:
        print(f'run_trials: --merge refused: {err}', file=sys.stderr)
        return 2
    for line in merged.missing:
        print(f'run_trials: --merge: WARNING: {line}', file=sys.stderr)
    for line in copy_tracking(merged, out):
        print(f'run_trials: --merge: tracking CSV not copied: {line}', file=sys.stderr)
    summary = write_results(out / 'results.json', merged.records, merged.planned, merged.meta)
    written = write_report(out, summary, merged.records, args.plots, redraw=True,
                           log=lambda text: print(f'run_trials: {text}', file=sys.stderr))
    print(f'run_trials: merged {len(args.merge)} shard folder(s) into {out}: {summary["trials"]} of '
          f'{summary["planned"]} trials, {summary["successes"]} successes, {len(written)} plots', flush=True)
    print(json.dumps(_final(summary)), flush=True)
    return 0 if summary['trials'] == merged.planned and summary['successes'] == merged.planned else 1


def _final(summary):
    """The figures of the last stdout line (a run's, and a merge's)."""
    return {k: summary.get(k) for k in ('trials', 'successes', 'success_rate', 'median_sim_s', 'median_wall_s',
                                        'collision_free_trials', 'mean_tracking_error_m', 'max_tracking_error_m',
                                        'slowest_state', 'run_wall_s')}


def main(argv=None):
    parser, args = parse_args(argv)
    if args.report_only:
        return report_only(args)
    if args.merge:
        return merge(args)
    from alandr.sim.world import load_world, resolve_world_path
    try:
        world_path = str(pathlib.Path(resolve_world_path(args.world)).resolve())
        load_world(world_path)
    except (OSError, ValueError) as err:
        parser.error(f'--world {args.world}: {err}')
    try:
        run = Run(args, world_path)
    except ValueError as err:
        parser.error(f'--resume: {err}')
    seeds = f'seeds {args.seed}..{args.seed + args.trials - 1}'
    if args.shard:
        k, n = args.shard
        seeds = (f'shard {k}/{n}: {run.planned} of {args.trials} trials (one in {n} from seed {args.seed + k - 1}) '
                 f'of {seeds}')
    else:
        seeds = f'{args.trials} trials, {seeds}'
    print(f'run_trials: {seeds}, world {world_path}, mode {args.mode}, rate {args.rate}, {args.jobs} job(s); results '
          f'in {run.out}' + (f'; resumed with {len(run.records)} finished' if run.records else ''), flush=True)
    stopped = []

    def on_signal(signum, _frame):
        stopped.append(signum)
        run.stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    jobs, count = [], min(args.jobs, run.seeds.qsize())    # no stack for no seed (a shard K > T, a done --resume)
    for k in range(count):
        job = Job(run, k)
        job.start()
        jobs.append(job)
        if k + 1 < count:
            run.stop.wait(20.0)        # stagger the start-ups: two stacks coming up at once starve each other
    while any(j.is_alive() for j in jobs):
        for j in jobs:
            j.join(0.5)
    with run.lock:
        summary = run.write()
    print(json.dumps(_final(summary)), flush=True)
    if stopped:
        return 130
    return 0 if summary['trials'] == run.planned and summary['successes'] == run.planned else 1


if __name__ == '__main__':
    sys.exit(main())
