# SPDX-License-Identifier: BSD-3-Clause
"""report.md of a trial run: the report's Table 1, the run's figures, per-state times, the failures, a table of the
trials (one row each) and their per-state times, and links to the Figures 17-20 plots.

The input is the dict summarize() returns (what results.json holds). write_report() is what run_trials calls after
every trial and for --report-only: which trials get figures is plot_choice()'s decision in both.
"""
import math
import os
import pathlib

from alandr.trials.plots import plot_trial
from alandr.trials.tracking import TASK_STATES, TO_BLOCK, TO_DROPOFF

STATE_ORDER = tuple(state for state, _ in TASK_STATES)


def _num(value, fmt='.1f', none='–'):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return none
    return format(value, fmt)


def _percent(fraction):
    return _num(None if fraction is None else 100.0 * fraction) + (' %' if fraction is not None else '')


def _pose(p):
    return '–' if not p else f'({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})'


def _cell(text):
    return str(text).replace('|', '\\|').replace('\n', ' ')


def _states(summary):
    seen = set(summary.get('state_median_s') or {})
    for t in summary.get('per_trial', []):
        seen.update(t.get('state_durations') or {})
    return [s for s in STATE_ORDER if s in seen] + sorted(seen - set(STATE_ORDER))


def render_report(summary, plots=()):
    """Markdown text. plots: file names (relative to the report) of the Figures 17-20 PNGs.

    >>> from alandr.trials.results import TrialRecord, summarize
    >>> text = render_report(summarize([TrialRecord(1, True, sim_s=200.0, wall_s=70.0)], meta={'world': 'w'}))
    >>> '| 1 | 1 | 100.0 |' in text
    True
    """
    n, ok = summary.get('trials', 0), summary.get('successes', 0)
    rate = summary.get('success_rate')
    lines = ['# Delivery trials', '']
    meta = [(k, summary[k]) for k in ('world', 'mode', 'rate', 'jobs', 'first_seed', 'planned', 'started_utc',
                                      'updated_utc') if k in summary]
    if meta:
        lines += [', '.join(f'{k} `{v}`' for k, v in meta), '']
    shard = summary.get('shard')
    if isinstance(shard, dict):
        k, count, first = shard.get('index'), shard.get('count'), summary.get('first_seed') or 0
        lines += [f'**Shard {k} of {count}** of a run of {shard.get("trials")} trials from seed {first}: only its '
                  f'share, seeds {first + k - 1}, {first + k - 1 + count}, ... (one in {count}). `run_trials --merge` '
                  "makes the run's report from the folders of all its shards.", '']
    if not summary.get('complete', True):
        lines += [f'**Incomplete run: {n} of {summary.get("planned")} trials finished.**', '']
    lines += ['**Table 1: Results for full task attempts.** A successful trial requires the robot to move to the '
              'block, pick it up, move to the deposit location, and drop it off; judged from ground truth (the block '
              'at rest on the table top within the drop-off tolerance). Robot start and block are drawn from the '
              "world's regions with the trial's seed; paths are planned on the SLAM map.", '',
              '| Number of Trials | Number of Successes | Percent Success |', '| ---: | ---: | ---: |',
              f'| {n} | {ok} | {_num(100.0 * rate if rate is not None else None)} |',
              '', 'The 2019 report: 30 trials, 30 successes, 100 % (hand-made paths, no SLAM in the loop).', '']
    lines += ['## Figures', '', '| figure | value |', '| --- | ---: |',
              f'| median sim time per delivery (all / successes) | {_num(summary.get("median_sim_s"))} s / '
              f'{_num(summary.get("median_sim_s_successes"))} s |',
              f'| median wall time per delivery (all / successes) | {_num(summary.get("median_wall_s"))} s / '
              f'{_num(summary.get("median_wall_s_successes"))} s |',
              f'| longest delivery (sim) | {_num(summary.get("max_sim_s"))} s |',
              f'| collision-free trials | {summary.get("collision_free_trials", "–")} of {n} |',
              f'| tracking error, mean of the trial means | {_num(summary.get("mean_tracking_error_m"), ".3f")} m |',
              f'| tracking error, largest | {_num(summary.get("max_tracking_error_m"), ".3f")} m |',
              f'| following a path: standing still (of which turning in place) | '
              f'{_percent(summary.get("still_fraction"))} ({_percent(summary.get("turning_fraction"))}) |',
              f'| following a path: mean speed | {_num(summary.get("mean_speed_mps"), ".3f")} m/s |',
              f'| real-time factor achieved (sim s / wall s) | {_num(summary.get("rtf"), ".2f")} |',
              f'| slowest state (median) | {summary.get("slowest_state") or "–"} |', '']
    states = _states(summary)
    if states:
        med, mean = summary.get('state_median_s') or {}, summary.get('state_mean_s') or {}
        lines += ['## Time per state (s of sim time, all visits of a trial)', '', '| state | median | mean |',
                  '| --- | ---: | ---: |']
        lines += [f'| {s} | {_num(med.get(s))} | {_num(mean.get(s))} |' for s in states]
        lines.append('')
    failures = summary.get('failures') or []
    lines += ['## Failures', '']
    groups = summary.get('failure_groups') or []
    if groups:
        lines += ['| kind | count | seeds |', '| --- | ---: | --- |']
        lines += [f'| {_cell(g["kind"])} | {g["count"]} | {", ".join(str(s) for s in g["seeds"])} |' for g in groups]
        lines.append('')
    if failures:
        lines += ['| seed | reason |', '| ---: | --- |']
        lines += [f'| {f["seed"]} | {_cell(f["reason"])} |' for f in failures]
    else:
        lines.append('None.')
    lines += ['', '## Trials', '',
              '| seed | success | reason | sim s | wall s | collisions | block to drop-off m | tracking mean m | '
              'tracking max m | start (x, y, yaw) | block (x, y, yaw) |',
              '| ---: | :---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |']
    for t in summary.get('per_trial', []):
        lines.append(f'| {t["seed"]} | {"yes" if t["success"] else "**no**"} | {_cell(t.get("reason") or "")} | '
                     f'{_num(t.get("sim_s"))} | {_num(t.get("wall_s"))} | {_num(t.get("collisions"), "d")} | '
                     f'{_num(t.get("block_distance_m"), ".3f")} | {_num(t.get("tracking_mean_m"), ".3f")} | '
                     f'{_num(t.get("tracking_max_m"), ".3f")} | {_pose(t.get("start"))} | {_pose(t.get("block"))} |')
    if states and summary.get('per_trial'):
        lines += ['', '## Time per state and trial (s of sim time)', '',
                  '| seed | ' + ' | '.join(states) + ' |', '| ---: |' + ' ---: |' * len(states)]
        for t in summary['per_trial']:
            d = t.get('state_durations') or {}
            lines.append(f'| {t["seed"]} | ' + ' | '.join(_num(d.get(s)) for s in states) + ' |')
    if plots:
        lines += ['', '## Figures 17-20 (tracking of two trials)', '']
        lines += [f'![{p}]({p})' for p in plots]
    lines.append('')
    return '\n'.join(lines)


def plot_choice(records, count):
    """Seeds of the trials drawn as Figures 17-20, in report order: trials with tracking samples on both legs first,
    then the others with samples, each group by seed; the drawing takes the first `count` it can draw.

    >>> from alandr.trials.results import TrialRecord
    >>> one = {TO_BLOCK: {'samples': 9}}
    >>> plot_choice([TrialRecord(s, True, tracking_csv=f'tracking/seed_{s}.csv', tracking_legs=legs) for s, legs in
    ...              ((3, one), (4, dict(one, to_dropoff={'samples': 5})), (5, {}))], 2)
    [4, 3]
    """
    tracked = sorted((r for r in records if r.tracking_csv and r.tracking_legs), key=lambda r: r.seed)
    both = [r.seed for r in tracked if TO_BLOCK in r.tracking_legs and TO_DROPOFF in r.tracking_legs]
    return both + [r.seed for r in tracked if r.seed not in both]


def write_report(out, summary, records, plots=2, redraw=False, log=print):
    """Draw the Figures 17-20 of the first `plots` trials of plot_choice() into out/plots/ (only the missing ones
    unless redraw; figures of trials no longer chosen are removed) and rewrite out/report.md atomically with them.
    Returns the figure files. A trial whose figures cannot be drawn is logged and the next one is taken."""
    out = pathlib.Path(out)
    plot_dir = out / 'plots'
    by_seed = {r.seed: r for r in records}
    figures, chosen = [], set()
    for seed in plot_choice(records, plots):
        if len(chosen) >= plots:
            break
        drawn = sorted(plot_dir.glob(f'seed_{seed}_fig*.png'))
        if redraw or not drawn:
            try:
                drawn = plot_trial(out / by_seed[seed].tracking_csv, plot_dir, f'seed_{seed}')
            except (OSError, ValueError) as err:
                log(f'plots of seed {seed}: {err}')
                continue
        chosen.add(seed)
        figures += drawn
    for stale in plot_dir.glob('seed_*_fig*.png'):
        if stale not in figures:
            stale.unlink()
    tmp = out / '.report.md.tmp'
    tmp.write_text(render_report(summary, [str(p.relative_to(out)) for p in figures]))
    os.replace(tmp, out / 'report.md')
    return figures
