# SPDX-License-Identifier: BSD-3-Clause
"""Trial seeds, one record per trial and their aggregation into results.json (the report's Table 1, bigger).

A trial is one delivery with the robot start and the block drawn from the world's regions with one seed
(sim/reset). Its verdict comes from ground truth only (alandr.task.evaluation); the task's own verdict is kept
beside it. summarize() turns the records into the figures of results.json; write_results() rewrites the file
atomically, so a run that is stopped at any moment leaves a complete file of the trials finished so far.
"""
import dataclasses
import json
import math
import os
import re
import statistics
import tempfile

# The run settings at the top of results.json, in the order run_trials writes them (report-only and --merge keep
# this order): what was run, then when. `shard` only in a --shard K/N run's folder: {index K, count N, trials T}.
RUN_KEYS = ('world', 'mode', 'rate', 'jobs', 'first_seed', 'launch_args', 'sim_timeout_s', 'wall_timeout_s',
            'restart_per_trial', 'shard', 'started_utc', 'resumed', 'updated_utc', 'run_wall_s')


def trial_seeds(first_seed, count):
    """The seeds of `count` trials starting at `first_seed`: S, S+1, ..., S+N-1.

    >>> trial_seeds(1, 3)
    [1, 2, 3]
    """
    first_seed, count = int(first_seed), int(count)
    if count < 1:
        raise ValueError(f'--trials must be at least 1, got {count}')
    if first_seed < 0:
        raise ValueError(f'--seed must be >= 0, got {first_seed}')
    return list(range(first_seed, first_seed + count))


@dataclasses.dataclass
class TrialRecord:
    """One finished (or failed to run) trial. Times in s; sim = sim time of the goal, wall = wall time of the goal."""
    seed: int
    success: bool                   # ground truth: the block at rest on the table top within tolerance
    reason: str = ''                # '' on success, else why (the task's reason first, else the ground truth's)
    task_success: bool = False      # the task's own verdict (deliver action result)
    task_reason: str = ''
    sim_s: float = None             # sim time from goal to result
    wall_s: float = None            # wall time from goal to result
    setup_wall_s: float = None      # wall time of reset + relocalisation before the goal
    collisions: int = None          # sim/collisions at the end (contacts since the reset)
    block_distance_m: float = None  # block centre to the drop-off point at the end (ground truth)
    state_durations: dict = dataclasses.field(default_factory=dict)   # state -> s of sim time (all visits)
    tracking_mean_m: float = None   # cross-track error of the ground-truth path against the followed paths
    tracking_max_m: float = None
    tracking_samples: int = 0
    tracking_legs: dict = dataclasses.field(default_factory=dict)     # leg -> {mean_m, max_m, samples}
    following_s: float = None       # sim time the base followed a path (tracking.TrialTracking.motion)
    still_fraction: float = None    # of following_s: standing (slower than 2 cm/s), turns in place included
    turning_fraction: float = None  # of following_s: standing and turning in place
    mean_speed_mps: float = None    # distance driven / following_s
    start: list = None              # robot start (x, y, yaw) in world
    block: list = None              # block start (x, y, yaw) in world
    job: int = 0                    # which parallel stack ran it
    stack: int = 0                  # how many stacks that job had started before (0 = its first)
    tracking_csv: str = ''          # file of the tracking samples, relative to the output directory

    def to_dict(self):
        return {k: _clean(v) for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, data):
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f'trial record: unknown key(s) {", ".join(unknown)}')
        if 'seed' not in data or 'success' not in data:
            raise ValueError('trial record: "seed" and "success" are required')
        return cls(**data)


def failed_record(seed, reason, **extra):
    """A trial that could not be run to its end (stack crashed, hung, timed out)."""
    return TrialRecord(seed=int(seed), success=False, reason=reason, task_reason=reason, **extra)


def _clean(value):
    """JSON-safe: NaN and inf become None (strict JSON has no NaN), tuples lists, numpy scalars floats."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    return value if math.isfinite(value) else None


def _median(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(values) if values else None


def _motion(records):
    """Over every trial, weighted by its time following a path: still_fraction, turning_fraction, mean_speed_mps;
    and the real-time factor achieved, sim s / wall s of the goals (rtf)."""
    moved = [r for r in records if r.following_s]
    total = sum(r.following_s for r in moved)
    timed = [r for r in records if r.sim_s is not None and r.wall_s]

    def weighted(name):
        return sum(getattr(r, name) * r.following_s for r in moved) / total if moved else None

    return {'following_s': total if moved else None, 'still_fraction': weighted('still_fraction'),
            'turning_fraction': weighted('turning_fraction'), 'mean_speed_mps': weighted('mean_speed_mps'),
            'rtf': sum(r.sim_s for r in timed) / sum(r.wall_s for r in timed) if timed else None}


def summarize(records, planned=None, meta=None):
    """The figures of results.json from a list of TrialRecord (in any order; sorted by seed in the output).

    >>> r = [TrialRecord(1, True, sim_s=200.0, wall_s=70.0), TrialRecord(2, False, 'Grasp: no blob', sim_s=300.0,
    ...      wall_s=100.0)]
    >>> s = summarize(r, planned=3)
    >>> s['trials'], s['successes'], s['success_rate'], s['median_sim_s'], s['complete']
    (2, 1, 0.5, 250.0, False)
    """
    records = sorted(records, key=lambda r: r.seed)
    n = len(records)
    ok = [r for r in records if r.success]
    states = {}
    for r in records:
        for name, d in r.state_durations.items():
            states.setdefault(name, []).append(d)
    state_medians = {name: _median(v) for name, v in states.items()}
    state_means = {name: (sum(v) / len(v) if v else None) for name, v in states.items()}
    slowest = max(state_medians, key=lambda k: state_medians[k] or 0.0) if state_medians else None
    tracked = [r for r in records if r.tracking_samples]
    collided = [r for r in records if r.collisions]
    out = {
        'trials': n,
        'successes': len(ok),
        'success_rate': (len(ok) / n) if n else None,
        'median_sim_s': _median([r.sim_s for r in records]),
        'median_wall_s': _median([r.wall_s for r in records]),
        'median_sim_s_successes': _median([r.sim_s for r in ok]),
        'median_wall_s_successes': _median([r.wall_s for r in ok]),
        'max_sim_s': max((r.sim_s for r in records if r.sim_s is not None), default=None),
        'planned': planned if planned is not None else n,
        'complete': planned is None or n >= planned,
        'collision_free_trials': n - len(collided),
        'collision_trials': [r.seed for r in collided],
        'mean_tracking_error_m': (sum(r.tracking_mean_m for r in tracked) / len(tracked)) if tracked else None,
        'max_tracking_error_m': max((r.tracking_max_m for r in tracked), default=None),
        **_motion(records),
        'state_median_s': state_medians,
        'state_mean_s': state_means,
        'slowest_state': slowest,
        'failures': [{'seed': r.seed, 'reason': r.reason} for r in records if not r.success],
        'failure_groups': failure_groups(records),
    }
    result = dict(meta or {})
    result.update(out)
    result['per_trial'] = [r.to_dict() for r in records]
    return _clean(result)


def failure_kind(reason):
    """A failure reason without its numbers and repeats, to count failures of one kind.

    >>> failure_kind('Grasp: no blob: not seen around (0.60, -0.20); no blob: not seen around (0.75, -0.20)')
    'Grasp: no blob: not seen around (#, #)'
    """
    first = reason.split(';')[0].strip()
    return re.sub(r'-?\d+(\.\d+)?', '#', first)


def failure_groups(records):
    """[{kind, count, seeds}] of the failed records, most frequent first."""
    groups = {}
    for r in sorted(records, key=lambda r: r.seed):
        if not r.success:
            groups.setdefault(failure_kind(r.reason or 'no reason'), []).append(r.seed)
    return [{'kind': k, 'count': len(v), 'seeds': v} for k, v in sorted(groups.items(), key=lambda kv: -len(kv[1]))]


def write_results(path, records, planned=None, meta=None):
    """Rewrite path (results.json) atomically with summarize(records, planned, meta); returns the summary."""
    summary = summarize(records, planned, meta)
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.results.', suffix='.json', dir=directory)
    try:
        with os.fdopen(fd, 'w') as f:
            json.dump(summary, f, indent=1, allow_nan=False)
            f.write('\n')
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return summary


def load_results(path):
    """(summary dict, list of TrialRecord) from a results.json; ValueError names the file on bad content."""
    try:
        with open(path) as f:
            data = json.load(f)
    except json.JSONDecodeError as err:
        raise ValueError(f'{path}: not JSON: {err}') from err
    if not isinstance(data, dict) or not isinstance(data.get('per_trial'), list):
        raise ValueError(f'{path}: no "per_trial" list: not a run_trials results.json')
    try:
        records = [TrialRecord.from_dict(t) for t in data['per_trial']]
    except (TypeError, ValueError) as err:
        raise ValueError(f'{path}: {err}') from err
    return data, records
