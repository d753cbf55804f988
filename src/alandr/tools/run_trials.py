# SPDX-License-Identifier: BSD-3-Clause
"""run_trials: N randomised deliveries (the report's Table 1 experiment, bigger) on J parallel stacks.

    rosrun alandr run_trials --world W --trials N --seed S --out DIR [--mode slam|amcl] [--jobs J] [--rate R]
                             [--sim-timeout 1200] [--wall-timeout S] [--restart-per-trial] [--plots 2]
    rosrun alandr run_trials --out DIR --report-only      # rewrite report.md and the plots from DIR/results.json
    rosrun alandr run_trials ... --resume                 # keep DIR/results.json's trials, run the missing seeds

Each job is one stack, `roslaunch alandr deliver.launch auto_start:=false rate:=R mode:=M world:=W` on its own free
master port, driven by a worker process (this module's worker_main, ROS_MASTER_URI set to that port). Seeds S..S+N-1
are dealt out to the jobs as they become free. Per trial with seed s the worker calls sim/reset(seed=s) (robot start
and block drawn from the world's regions), publishes /initialpose (frame map = world) at the returned start, waits
until tf map -> base_link agrees with it and SLAM has published a new map, sends the `deliver` goal, waits at most
--sim-timeout s of sim time, judges the result from ground truth (alandr.task.evaluation on sim/get_block_pose, as
task_node.judge does), reads sim/collisions, and measures the cross-track error of the ground-truth path against
every path sent to follow_path. A stack that fails to start, hangs (clock stopped, a service does not answer, no
result within the wall timeout) or dies is killed, the trial is recorded as failed with the reason, and a new
stack takes the next seed.

Output: one progress line per finished trial on stdout; DIR/results.json and DIR/report.md rewritten after every
trial (alandr.trials.results / report); DIR/tracking/seed_<s>.csv (+ _paths.csv) per trial; the report's Figures
17-20 as DIR/plots/seed_<s>_fig17..20.png for the first two trials with tracking samples on both legs;
DIR/logs/ the stacks' and workers' output. Exit status 0 when every trial succeeded, 1 otherwise, 2 bad arguments,
130 when stopped by SIGINT/SIGTERM (results so far are kept).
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

from alandr.trials import plots as trial_plots
from alandr.trials.report import render_report
from alandr.trials.results import TrialRecord, failed_record, load_results, trial_seeds, write_results

PROTOCOL_PREFIX = '@@'
GOAL_STATUS = {0: 'PENDING', 1: 'ACTIVE', 2: 'PREEMPTED', 3: 'SUCCEEDED', 4: 'ABORTED', 5: 'REJECTED',
               6: 'PREEMPTING', 7: 'RECALLING', 8: 'RECALLED', 9: 'LOST'}   # actionlib_msgs/GoalStatus
WORKER_CODE = ('import sys; from alandr.tools import run_trials; '
               'sys.exit(run_trials.worker_main())')


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog='run_trials', description=__doc__.splitlines()[0])
    p.add_argument('--world', help='world file (absolute, or relative to the package)')
    p.add_argument('--trials', type=int, help='number of trials N')
    p.add_argument('--seed', type=int, help='first seed S (trials use S..S+N-1)')
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--resume', action='store_true',
                   help='keep the trials of an existing DIR/results.json and run only the seeds it lacks')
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
    if not args.report_only:
        missing = [f'--{n}' for n in ('world', 'trials', 'seed') if getattr(args, n) is None]
        if missing:
            p.error(f'the following arguments are required: {", ".join(missing)}')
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
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def utc_now():
    return datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')


# ------------------------------------------------------------------------------------------------ process trees
def descendants(pid):
    """PIDs of every process below pid (from /proc; roslaunch starts its nodes in their own sessions, so killing a
    process group is not enough)."""
    children = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as f:
                stat = f.read()
            ppid = int(stat[stat.rindex(')') + 2:].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _alive(pid):
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split(')')[-1].split()[0] != 'Z'
    except OSError:
        return False


def kill_tree(proc, first_signal=signal.SIGINT, grace_s=20.0):
    """Stop a process and everything below it: first_signal to the root, then SIGKILL to whatever is left."""
    if proc is None:
        return
    tree = descendants(proc.pid)
    if proc.poll() is None:
        try:
            proc.send_signal(first_signal)
        except OSError:
            pass
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            pass
    if proc.poll() is None:
        tree += descendants(proc.pid)
        proc.kill()
    deadline = time.monotonic() + 5.0      # roslaunch escalates SIGINT -> SIGTERM -> SIGKILL on its own nodes
    while any(_alive(pid) for pid in tree) and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in tree:
        if _alive(pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
    try:
        proc.wait(5.0)
    except subprocess.TimeoutExpired:
        pass


# ------------------------------------------------------------------------------------------------ orchestrator
class Run:
    """The shared state of a run: seeds to deal, finished records, the output files."""

    def __init__(self, args, world_path):
        self.args, self.world_path = args, world_path
        self.out = pathlib.Path(args.out).resolve()
        for sub in ('logs', 'tracking', 'plots'):
            (self.out / sub).mkdir(parents=True, exist_ok=True)
        self.records, self.plotted = [], []
        if args.resume and (self.out / 'results.json').exists():
            _, done = load_results(self.out / 'results.json')     # ValueError names the file
            wanted = set(trial_seeds(args.seed, args.trials))
            self.records = [r for r in done if r.seed in wanted]
            self.plotted = sorted((self.out / 'plots').glob('seed_*_fig*.png'))
        self.seeds = queue.Queue()
        finished = {r.seed for r in self.records}
        for s in trial_seeds(args.seed, args.trials):
            if s not in finished:
                self.seeds.put(s)
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.meta = {'world': world_path, 'mode': args.mode, 'rate': args.rate, 'jobs': args.jobs,
                     'first_seed': args.seed, 'sim_timeout_s': args.sim_timeout, 'wall_timeout_s': args.wall_timeout,
                     'restart_per_trial': args.restart_per_trial, 'started_utc': utc_now(),
                     'resumed': bool(self.records)}
        self.t0 = time.monotonic()
        self.write()

    def write(self):
        meta = dict(self.meta, updated_utc=utc_now(), run_wall_s=round(time.monotonic() - self.t0, 1))
        summary = write_results(self.out / 'results.json', self.records, self.args.trials, meta)
        plots = [str(p.relative_to(self.out)) for p in self.plotted]
        text = render_report(summary, plots)
        tmp = self.out / '.report.md.tmp'
        tmp.write_text(text)
        os.replace(tmp, self.out / 'report.md')
        return summary

    def finished(self, record):
        with self.lock:
            self.records.append(record)
            n, ok = len(self.records), sum(r.success for r in self.records)
            self._maybe_plot(record)
            self.write()
        verdict = 'success' if record.success else f'FAILED ({record.reason})'
        print(f'run_trials: trial {n}/{self.args.trials} seed {record.seed}: {verdict}; '
              f'sim {_fmt(record.sim_s)} s, wall {_fmt(record.wall_s)} s [job {record.job}]; '
              f'{ok}/{n} successes', flush=True)

    def plotted_trials(self):
        return {p.name.split('_fig')[0] for p in self.plotted}

    def plot_fallback(self):
        """At the end: when fewer trials than --plots drove both legs, draw the first ones with any samples."""
        for record in sorted(self.records, key=lambda r: r.seed):
            self._maybe_plot(record, both_legs=False)

    def _maybe_plot(self, record, both_legs=True):
        plotted = self.plotted_trials()
        if len(plotted) >= self.args.plots or not record.tracking_csv or f'seed_{record.seed}' in plotted:
            return
        legs = record.tracking_legs or {}
        if both_legs and not ('to_block' in legs and 'to_dropoff' in legs):
            return
        try:
            self.plotted += trial_plots.plot_trial(self.out / record.tracking_csv, self.out / 'plots',
                                                   f'seed_{record.seed}')
        except (OSError, ValueError) as err:
            print(f'run_trials: plots of seed {record.seed}: {err}', flush=True)


def _fmt(v):
    return '-' if v is None or (isinstance(v, float) and not math.isfinite(v)) else f'{v:.1f}'


class Job(threading.Thread):
    """One stack at a time, driven by a worker process; takes seeds from the run until there are none."""

    def __init__(self, run, index):
        super().__init__(name=f'job{index}', daemon=True)
        self.run_, self.index = run, index
        self.proc, self.lines, self.stacks = None, None, 0

    def log(self, text):
        print(f'run_trials: [job {self.index}] {text}', flush=True)

    def start_worker(self):
        args = self.run_.args
        port = free_port()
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
        self.proc = subprocess.Popen(
            [sys.executable, '-c', WORKER_CODE, json.dumps(cfg)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            env=env, text=True, bufsize=1, start_new_session=True)
        self.lines = queue.Queue()
        threading.Thread(target=self._read, args=(self.proc, self.lines), daemon=True).start()
        self.log(f'stack {tag} on port {port} (worker pid {self.proc.pid})')
        return self.expect('READY', args.startup_timeout + 60.0)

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
    meta = {k: v for k, v in data.items() if k in ('world', 'mode', 'rate', 'jobs', 'first_seed', 'sim_timeout_s',
                                                   'wall_timeout_s', 'restart_per_trial', 'started_utc',
                                                   'updated_utc', 'run_wall_s')}
    planned = data.get('planned', len(records))
    summary = write_results(out / 'results.json', records, planned, meta)
    written, done = [], set()
    for both in (True, False):
        for r in sorted(records, key=lambda r: r.seed):
            legs = r.tracking_legs or {}
            if len(done) >= args.plots or r.seed in done or not r.tracking_csv or not legs or \
                    (both and not ('to_block' in legs and 'to_dropoff' in legs)):
                continue
            try:
                written += trial_plots.plot_trial(out / r.tracking_csv, out / 'plots', f'seed_{r.seed}')
                done.add(r.seed)
            except (OSError, ValueError) as err:
                print(f'run_trials: plots of seed {r.seed}: {err}', file=sys.stderr)
    (out / 'report.md').write_text(render_report(summary, [str(p.relative_to(out)) for p in written]))
    print(f'run_trials: wrote {out / "report.md"} ({summary["trials"]} trials, {summary["successes"]} successes) '
          f'and {len(written)} plots', flush=True)
    return 0


def main(argv=None):
    parser, args = parse_args(argv)
    if args.report_only:
        return report_only(args)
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
    print(f'run_trials: {args.trials} trials, seeds {args.seed}..{args.seed + args.trials - 1}, world {world_path}, '
          f'mode {args.mode}, rate {args.rate}, {args.jobs} job(s); results in {run.out}'
          + (f'; resumed with {len(run.records)} finished' if run.records else ''), flush=True)
    stopped = []

    def on_signal(signum, _frame):
        stopped.append(signum)
        run.stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    jobs = []
    for k in range(args.jobs):
        job = Job(run, k)
        job.start()
        jobs.append(job)
        if k + 1 < args.jobs:
            run.stop.wait(20.0)        # stagger the start-ups: two stacks coming up at once starve each other
    while any(j.is_alive() for j in jobs):
        for j in jobs:
            j.join(0.5)
    with run.lock:
        run.plot_fallback()
        summary = run.write()
    print(json.dumps({k: summary[k] for k in ('trials', 'successes', 'success_rate', 'median_sim_s',
                                              'median_wall_s', 'collision_free_trials', 'mean_tracking_error_m',
                                              'max_tracking_error_m', 'slowest_state', 'run_wall_s')}), flush=True)
    if stopped:
        return 130
    return 0 if summary['trials'] == args.trials and summary['successes'] == args.trials else 1


# ------------------------------------------------------------------------------------------------ worker
class TrialError(Exception):
    """A trial that cannot go on; restart says whether the stack must be replaced."""

    def __init__(self, reason, restart=False):
        super().__init__(reason)
        self.reason, self.restart = reason, restart


def worker_main(argv=None):
    """One stack: start roslaunch on cfg['port'], then run the seeds read from stdin ('quit' or EOF ends)."""
    cfg = json.loads((sys.argv if argv is None else argv)[1])
    proto = os.fdopen(os.dup(1), 'w', buffering=1)
    log = open(cfg['worker_log'], 'a', buffering=1)
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    sys.stdout = os.fdopen(1, 'w', buffering=1)
    sys.stderr = os.fdopen(2, 'w', buffering=1)

    def send(text):
        proto.write(PROTOCOL_PREFIX + text + '\n')
        proto.flush()

    def on_term(signum, _frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    launch = None
    try:
        cmd = ['roslaunch', '-p', str(cfg['port']), 'alandr', 'deliver.launch', 'auto_start:=false',
               f'rate:={cfg["rate"]}', f'mode:={cfg["mode"]}', f'world:={cfg["world"]}'] + cfg['launch_args']
        print(f'worker: {" ".join(cmd)}', flush=True)
        with open(cfg['stack_log'], 'a') as stack_log:
            launch = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=stack_log, stderr=subprocess.STDOUT)
        try:
            worker = Worker(cfg, launch)
            worker.setup()
        except TrialError as err:
            send(f'ERROR {err.reason}')
            return 1
        send('READY')
        for line in sys.stdin:
            line = line.strip()
            if not line or line == 'quit':
                break
            record, restart = worker.trial(int(line))
            data = record.to_dict()
            data['restart'] = restart
            send('RESULT ' + json.dumps(data))
            if restart:
                break
        return 0
    finally:
        if launch is not None:
            kill_tree(launch, signal.SIGINT, grace_s=25.0)
        try:
            import rospy
            rospy.signal_shutdown('run_trials worker done')
        except Exception:  # noqa: BLE001 (best effort at exit)
            pass


class Worker:
    """The ROS client of one stack (imports rospy: only the worker process talks to a master)."""

    def __init__(self, cfg, launch):
        self.cfg, self.launch = cfg, launch
        self.world = cfg['world']
        self.lock = threading.Lock()
        self.tracking = None
        self.active_goal = None
        self.state = ''
        self.collisions = (None, -1.0)
        self.map_stamp = -1.0
        self.last_gt = -1.0
        self.clock_seen = (0.0, time.monotonic())

    # --- waiting without trusting the clock
    def _alive(self):
        if self.launch.poll() is not None:
            raise TrialError(f'stack: roslaunch exited with status {self.launch.returncode}', restart=True)

    def _sim_now(self):
        import rospy
        now = rospy.get_time()
        last, wall = self.clock_seen
        if now != last:
            self.clock_seen = (now, time.monotonic())
        elif now > 0 and time.monotonic() - wall > 90.0:
            raise TrialError(f'stack: sim clock stopped at {now:.1f} s for 90 s wall (hung)', restart=True)
        return now

    def wait_until(self, condition, sim_s, wall_s, what):
        """Poll condition() until true; TrialError after sim_s of sim time or wall_s of wall time."""
        start_sim, start_wall = self._sim_now(), time.monotonic()
        while True:
            self._alive()
            value = condition()
            if value:
                return value
            if self._sim_now() - start_sim > sim_s or time.monotonic() - start_wall > wall_s:
                raise TrialError(f'{what}: not within {sim_s:.0f} s sim / {wall_s:.0f} s wall')
            time.sleep(0.05)

    def call(self, proxy, timeout_s=60.0, **req):
        """A service call that cannot hang the worker: TrialError(restart) when no answer within timeout_s wall."""
        box = {}

        def target():
            try:
                box['reply'] = proxy(**req)
            except Exception as err:  # noqa: BLE001 (any failure of the call is the trial's reason)
                box['error'] = err
        t = threading.Thread(target=target, daemon=True)
        t.start()
        t.join(timeout_s)
        if t.is_alive():
            raise TrialError(f'stack: {proxy.resolved_name} did not answer within {timeout_s:.0f} s wall',
                             restart=True)
        if 'error' in box:
            raise TrialError(f'{proxy.resolved_name}: {box["error"]}')
        return box['reply']

    # --- start-up
    def setup(self):
        import rosgraph
        deadline = time.monotonic() + self.cfg['startup_timeout']
        master = rosgraph.Master('/run_trials_worker')
        while True:
            self._alive()
            try:
                master.getPid()
                if master.hasParam('/use_sim_time'):
                    break
            except (OSError, rosgraph.MasterException):
                pass
            if time.monotonic() > deadline:
                raise TrialError(f'stack: no master with /use_sim_time on port {self.cfg["port"]} within '
                                 f'{self.cfg["startup_timeout"]:.0f} s', restart=True)
            time.sleep(0.5)
        import rospy
        import tf2_ros
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import OccupancyGrid, Odometry
        from std_msgs.msg import UInt32

        from alandr.msg import DeliverAction, FollowPathActionGoal, FollowPathActionResult
        from alandr.nodes.action_client import GoalClient
        from alandr.srv import GetBlockPose, ResetSim
        rospy.init_node('run_trials_worker', anonymous=True, disable_signals=True)
        self.tf = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        self.initialpose = rospy.Publisher('initialpose', PoseWithCovarianceStamped, queue_size=2)
        rospy.Subscriber('ground_truth', Odometry, self._on_ground_truth, queue_size=20)
        rospy.Subscriber('sim/collisions', UInt32, self._on_collisions, queue_size=5)
        rospy.Subscriber('map', OccupancyGrid, self._on_map, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('follow_path/goal', FollowPathActionGoal, self._on_follow_goal, queue_size=10)
        rospy.Subscriber('follow_path/result', FollowPathActionResult, self._on_follow_result, queue_size=10)
        self.client = GoalClient('deliver', DeliverAction)
        self.reset = rospy.ServiceProxy('sim/reset', ResetSim)
        self.get_block = rospy.ServiceProxy('sim/get_block_pose', GetBlockPose)
        left = lambda: max(1.0, deadline - time.monotonic())  # noqa: E731
        self.wait_until(lambda: rospy.get_time() > 0, 1e9, left(), 'stack: sim clock')
        self.wait_until(lambda: self.client.wait_for_server(rospy.Duration(0.5)), 1e9, left(),
                        'stack: deliver action server')
        self.wait_until(lambda: self._has_service('sim/reset') and self._has_service('sim/get_block_pose'), 1e9,
                        left(), 'stack: sim/reset and sim/get_block_pose')
        self.wait_until(lambda: self.initialpose.get_num_connections() > 0, 1e9, left(),
                        'stack: a subscriber of initialpose (SLAM or the localiser)')
        print(f'worker: stack ready at sim time {rospy.get_time():.1f} s', flush=True)

    @staticmethod
    def _has_service(name):
        import rosgraph
        try:
            return bool(rosgraph.Master('/run_trials_worker').lookupService('/' + name))
        except Exception:  # noqa: BLE001 (not registered yet, or the master is busy)
            return False

    # --- callbacks
    def _on_ground_truth(self, msg):
        t = msg.header.stamp.to_sec()
        if t - self.last_gt < 0.1:
            return
        self.last_gt = t
        q = msg.pose.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        with self.lock:
            if self.tracking is not None:
                self.tracking.add(t, (msg.pose.pose.position.x, msg.pose.pose.position.y, yaw))

    def _on_collisions(self, msg):
        import rospy
        self.collisions = (int(msg.data), rospy.get_time())

    def _on_map(self, msg):
        import rospy
        stamp = msg.header.stamp.to_sec()
        self.map_stamp = stamp if stamp > 0 else rospy.get_time()

    def _on_follow_goal(self, msg):
        path = msg.goal.path
        points = [(p.pose.position.x, p.pose.position.y) for p in path.poses]
        frame = path.header.frame_id or 'map'
        if frame != 'world' and points:
            try:
                import rospy
                t = self.tf.lookup_transform('world', frame, rospy.Time(0), rospy.Duration(0.5)).transform
                yaw = 2.0 * math.atan2(t.rotation.z, t.rotation.w)
                c, s = math.cos(yaw), math.sin(yaw)
                points = [(t.translation.x + c * x - s * y, t.translation.y + s * x + c * y) for x, y in points]
            except Exception as err:  # noqa: BLE001 (tf errors: the path is used as it is; map = world here)
                print(f'worker: follow_path goal in {frame}: no tf to world ({err}); used as world', flush=True)
        with self.lock:
            if self.tracking is not None:
                self.tracking.start(points, self.state, msg.header.stamp.to_sec())
                self.active_goal = msg.goal_id.id

    def _on_follow_result(self, msg):
        with self.lock:
            if self.tracking is not None and msg.status.goal_id.id == self.active_goal:
                self.tracking.stop()
                self.active_goal = None

    def _on_feedback(self, fb):
        self.state = fb.state

    # --- one trial
    def relocalise(self, start):
        import rospy
        from geometry_msgs.msg import PoseWithCovarianceStamped
        x, y, yaw = start
        last_error = 'no tf map -> base_link'
        for _ in range(3):
            sent = rospy.get_time()
            msg = PoseWithCovarianceStamped()
            msg.header.frame_id, msg.header.stamp = 'map', rospy.Time.now()
            msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
            msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            cov = [0.0] * 36
            cov[0] = cov[7] = 0.01 ** 2
            cov[35] = 0.01 ** 2
            msg.pose.covariance = cov
            self.initialpose.publish(msg)
            deadline_sim, deadline_wall = sent + 8.0, time.monotonic() + 60.0
            agreed_at = None
            while self._sim_now() < deadline_sim and time.monotonic() < deadline_wall:
                self._alive()
                err = self._pose_error(start)
                fresh = self.cfg['mode'] != 'slam' or self.map_stamp > sent
                if err is not None:
                    last_error = f'map -> base_link {err[0]:.3f} m / {err[1]:.3f} rad from the start pose' + (
                        '' if fresh else ', no new map')
                if err is not None and err[0] < 0.05 and err[1] < 0.05 and fresh:
                    agreed_at = agreed_at or rospy.get_time()
                    if rospy.get_time() - agreed_at >= 1.0:       # and it stays there (no stale scan moved it)
                        return
                else:
                    agreed_at = None
                time.sleep(0.05)
        raise TrialError(f'relocalise: {last_error} after 3 initialpose messages', restart=True)

    def _pose_error(self, start):
        import rospy
        try:
            t = self.tf.lookup_transform('map', 'base_link', rospy.Time(0), rospy.Duration(0.2)).transform
        except Exception:  # noqa: BLE001 (not yet)
            return None
        yaw = 2.0 * math.atan2(t.rotation.z, t.rotation.w)
        return (math.hypot(t.translation.x - start[0], t.translation.y - start[1]),
                abs(math.remainder(yaw - start[2], 2 * math.pi)))

    def judge(self):
        from alandr.sim.world import load_world
        from alandr.task.evaluation import judge_delivery
        a = self.call(self.get_block)
        t = self._sim_now()
        self.wait_until(lambda: self._sim_now() >= t + 1.0, 10.0, 60.0, 'judge: sim time')
        b = self.call(self.get_block)
        dt = max((b.stamp - a.stamp).to_sec(), 1e-6)
        speed = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) / dt
        return judge_delivery(load_world(self.world), (b.x, b.y, b.z), speed)

    def trial(self, seed):
        """(TrialRecord, restart) for one seed; never raises for a trial's failure."""
        from alandr.trials.tracking import TrialTracking
        wall0 = time.monotonic()
        record = TrialRecord(seed=seed, success=False)
        restart = False
        try:
            reply = self.call(self.reset, seed=seed)
            if not reply.success:
                raise TrialError(f'sim/reset: {reply.message}')
            record.start = [reply.robot_x, reply.robot_y, reply.robot_yaw]
            record.block = [reply.block_x, reply.block_y, reply.block_yaw]
            print(f'worker: seed {seed}: start {record.start}, block {record.block}', flush=True)
            t = self._sim_now()
            self.wait_until(lambda: self._sim_now() >= t + 0.5, 10.0, 60.0, 'reset: sim time')  # pre-reset scans out
            self.relocalise(record.start)
            record.setup_wall_s = time.monotonic() - wall0
            self._deliver(record, TrialTracking())
            verdict = self.judge()
            record.block_distance_m = verdict.distance_m
            record.success = verdict.success
            record.reason = '' if verdict.success else (record.task_reason or f'ground truth: {verdict.reason}')
            if record.task_success and not verdict.success:
                record.reason = f'ground truth: {verdict.reason} (the task said success)'
        except TrialError as err:
            record.success, record.reason = False, err.reason
            record.task_reason = record.task_reason or err.reason
            restart = err.restart
        except Exception as err:  # noqa: BLE001 (a bug or a ROS error: record it, replace the stack)
            record.success, record.reason, restart = False, f'worker: {type(err).__name__}: {err}', True
        self._finish_tracking(record)
        record.collisions = self.collisions[0]
        print(f'worker: seed {seed}: {"success" if record.success else "failed: " + record.reason}', flush=True)
        return record, restart

    def _deliver(self, record, tracking):
        import rospy
        from actionlib_msgs.msg import GoalStatus

        from alandr.msg import DeliverGoal
        with self.lock:
            self.tracking, self.active_goal, self.state = tracking, None, 'Initialise'
        sim0, wall0 = self._sim_now(), time.monotonic()
        self.client.send_goal(DeliverGoal(world=self.world), feedback_cb=self._on_feedback)
        done = False
        try:
            self.wait_until(lambda: self.client.get_state() not in (GoalStatus.PENDING, GoalStatus.ACTIVE),
                            self.cfg['sim_timeout'], self.cfg['wall_timeout'], 'deliver')
            done = True
        except TrialError as err:
            if err.restart:
                raise
            reason = f'timeout: no result within {self.cfg["sim_timeout"]:.0f} s sim / ' \
                     f'{self.cfg["wall_timeout"]:.0f} s wall (state {self.state})'
            self.client.cancel_goal()
            try:
                self.wait_until(lambda: self.client.get_state() not in (GoalStatus.PENDING, GoalStatus.ACTIVE,
                                                                        GoalStatus.PREEMPTING),
                                60.0, 60.0, 'cancel')
            except TrialError:
                raise TrialError(reason + '; the goal did not end when cancelled', restart=True)
        finally:
            record.sim_s, record.wall_s = rospy.get_time() - sim0, time.monotonic() - wall0
        result = self.client.get_result()
        if result is not None:
            record.state_durations = {n: float(d) for n, d in zip(result.state_names, result.state_durations)}
            record.task_success, record.task_reason = bool(result.success), result.reason
        if not done:
            record.task_reason = reason
        elif not record.task_success and not record.task_reason:
            # no result or one without a reason: an exception in task_node's execute callback, a lost goal
            status = self.client.get_state()
            name = GOAL_STATUS.get(status, str(status))
            text = self.client.get_goal_status_text()
            record.task_reason = f'deliver: goal {name}' + (f': {text}' if text else ' without a reason')

    def _finish_tracking(self, record):
        with self.lock:
            tracking, self.tracking = self.tracking, None
        if tracking is None:
            return
        s = tracking.summary()
        record.tracking_mean_m, record.tracking_max_m, record.tracking_samples = s['mean_m'], s['max_m'], s['samples']
        record.tracking_legs = tracking.leg_summaries()
        if s['samples']:
            name = f'seed_{record.seed}'
            try:
                tracking.write_csv(os.path.join(self.cfg['tracking_dir'], name + '.csv'))
                tracking.write_paths(os.path.join(self.cfg['tracking_dir'], name + '_paths.csv'))
                record.tracking_csv = os.path.join('tracking', name + '.csv')
            except OSError as err:
                print(f'worker: tracking CSV of seed {record.seed}: {err}', flush=True)


if __name__ == '__main__':
    sys.exit(main())
