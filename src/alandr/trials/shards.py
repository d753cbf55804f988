# SPDX-License-Identifier: BSD-3-Clause
"""One run of trials over many machines: `run_trials --shard K/N` runs shard K's share of the seeds S..S+T-1 into its
own folder; `run_trials --merge DIR ...` makes from the shards' folders the results.json a single run of S..S+T-1
would have written (its report.md and figures are then written as for any run: alandr.trials.report.write_report).

Shares are round-robin: seed S+i belongs to shard (i mod N) + 1. Not contiguous blocks, because
  * a seed's shard does not depend on T: the same N with a larger T (more trials later) keeps every finished trial
    in the shard and folder that ran it, so `--resume` continues each shard; blocks would move most seeds;
  * a shard stopped early (a time limit, a preempted node) has finished the first seeds of its share, so the union
    of stopped shards is, like a stopped single run, the start of the range with a ragged end, not N islands;
  * shares differ in size by at most one seed, as equal blocks would.
N > T is allowed: shards K > T have no seeds (they write an empty results.json, so that every folder merges).

A shard's results.json is a run's, with planned = the size of its share and "shard": {index K, count N, trials T}
among the run settings (first_seed is S). The merge refuses (ValueError): a folder without results.json or whose
results.json is not a shard's, shards of different runs (world, mode, rate, first_seed, launch_args, timeouts,
restart_per_trial, N or T differ), a seed in two folders, the same shard in two folders, a seed outside its shard's
share. Seeds of the range that no folder has (a shard stopped, failed or not given) do not stop it: they are named
(MergedRun.missing) and the merged run is incomplete (planned T, "complete": false), as a single run stopped with
the same trials finished would be: its report says so, and a later merge with the rest of the folders completes it.
"""
import dataclasses
import pathlib
import re
import shutil

from alandr.trials.results import RUN_KEYS, load_results, trial_seeds

# Settings that make two shards parts of one run; jobs (stacks per machine) and the times may differ.
SAME_RUN_KEYS = ('world', 'mode', 'rate', 'first_seed', 'launch_args', 'sim_timeout_s', 'wall_timeout_s',
                 'restart_per_trial')


def parse_shard(text):
    """(K, N) from 'K/N' with 1 <= K <= N; ValueError says what is wrong (the caller names the value).

    >>> parse_shard('2/3')
    (2, 3)
    """
    m = re.fullmatch(r'\s*(\d+)\s*/\s*(\d+)\s*', str(text))
    if not m:
        raise ValueError('expected K/N, two whole numbers with 1 <= K <= N (shard K of N), e.g. 2/8')
    k, n = int(m.group(1)), int(m.group(2))
    if n < 1:
        raise ValueError(f'N (the number of shards) must be at least 1, got {n}')
    if not 1 <= k <= n:
        raise ValueError(f'K (this shard) must be between 1 and N = {n}, got {k}')
    return k, n


def shard_seeds(first_seed, count, k, n):
    """The seeds of shard k of n of the trials S..S+T-1 (first_seed S, count T): S+k-1, S+k-1+n, ... (round-robin).

    >>> shard_seeds(1, 10, 2, 3), shard_seeds(1, 10, 3, 3), shard_seeds(1, 2, 3, 3)
    ([2, 5, 8], [3, 6, 9], [])
    """
    parse_shard(f'{k}/{n}')
    return trial_seeds(first_seed, count)[k - 1::n]


def seed_text(seeds):
    """Seeds as text, runs of consecutive seeds as A..B.

    >>> seed_text([1, 2, 3, 5, 8, 9])
    '1..3, 5, 8..9'
    """
    parts, seeds = [], sorted(seeds)
    i = 0
    while i < len(seeds):
        j = i
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        parts.append(str(seeds[i]) if i == j else f'{seeds[i]}..{seeds[j]}')
        i = j + 1
    return ', '.join(parts)


@dataclasses.dataclass
class MergedRun:
    """What merge_shards() found: the run's settings (results.json's first keys), planned trials T, the records of
    every shard, the folder each seed's record came from, and a sentence per shard that lacks seeds."""
    meta: dict
    planned: int
    records: list
    sources: dict
    missing: list


def _shard_of(path, data):
    shard = data.get('shard')
    if not isinstance(shard, dict):
        raise ValueError(f'{path}: not a shard\'s results.json (no "shard" entry: written without --shard K/N)')
    try:
        k, n, trials = int(shard['index']), int(shard['count']), int(shard['trials'])
        first = int(data['first_seed'])
        parse_shard(f'{k}/{n}')
        trial_seeds(first, trials)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f'{path}: bad "shard" {shard!r} or "first_seed" {data.get("first_seed")!r}: {err}') from err
    return k, n, trials, first


def merge_shards(folders, out=None):
    """MergedRun of the shards' folders (each with a run_trials --shard results.json); ValueError names the folder(s)
    and what does not fit. out: the merge's own folder, refused when it is one of the shards'."""
    folders = [pathlib.Path(f) for f in folders]
    if not folders:
        raise ValueError('no shard folders given')
    if out is not None:
        for folder in folders:
            if folder.resolve() == pathlib.Path(out).resolve():
                raise ValueError(f'--out {out} is the shard folder {folder}: the merge would overwrite its '
                                 'results.json; give the merge a folder of its own')
    shards = []
    for folder in folders:
        path = folder / 'results.json'
        if not path.is_file():
            raise ValueError(f'{folder}: no results.json (not a run_trials output folder, or its shard never started)')
        data, records = load_results(path)
        shards.append((folder, data, records, _shard_of(path, data)))
    folder0, data0, _, (_, n, trials, first) = shards[0]
    for folder, data, _, (_, n_i, trials_i, _) in shards[1:]:
        for key, a, b in [('shard count N', n, n_i), ('trials T', trials, trials_i)] + [
                (key, data0.get(key), data.get(key)) for key in SAME_RUN_KEYS]:
            if a != b:
                raise ValueError(f'{folder0} and {folder} are shards of different runs: {key} {a!r} != {b!r}')
    sources, index_folder = {}, {}
    for folder, _, records, (k, _, _, _) in shards:
        for r in records:
            if r.seed in sources:
                raise ValueError(f'seed {r.seed} is in two shards: {sources[r.seed]} and {folder}')
            sources[r.seed] = folder
        if k in index_folder:
            raise ValueError(f'shard {k}/{n} is given twice: {index_folder[k]} and {folder}')
        index_folder[k] = folder
        share = set(shard_seeds(first, trials, k, n))
        stray = sorted(r.seed for r in records if r.seed not in share)
        if stray:
            raise ValueError(f'{folder}: seed(s) {seed_text(stray)} are not of shard {k}/{n}\'s share of '
                             f'{first}..{first + trials - 1} (round-robin)')
    missing = []
    for k in range(1, n + 1):
        share = shard_seeds(first, trials, k, n)
        lacking = [s for s in share if s not in sources]
        if not lacking:
            continue
        if k not in index_folder:
            listed = ', '.join(str(s) for s in share[:2]) + (f', ..., {share[-1]}' if len(share) > 2 else '')
            missing.append(f'shard {k}/{n}: no folder given: all its {len(share)} seed(s) {listed} (one in {n}) '
                           'are missing')
        else:
            missing.append(f'shard {k}/{n} ({index_folder[k]}): {len(lacking)} of its {len(share)} seeds have no '
                           f'trial: {", ".join(str(s) for s in lacking)}')
    datas = [d for _, d, _, _ in shards]
    meta = {key: data0[key] for key in RUN_KEYS if key in data0 and key != 'shard'}
    for key, pick in (('jobs', sum), ('started_utc', min), ('updated_utc', max), ('run_wall_s', max),
                      ('resumed', any)):
        values = [d[key] for d in datas if d.get(key) is not None]
        if key in meta and values:
            meta[key] = pick(values)
    records = sorted((r for _, _, rs, _ in shards for r in rs), key=lambda r: r.seed)
    return MergedRun(meta, trials, records, sources, missing)


def copy_tracking(merged, out):
    """Copy each trial's tracking CSV (and its _paths.csv) from its shard's folder into out (same relative names, so
    that the merged results.json's tracking_csv holds there). Returns a sentence per file that could not be copied."""
    out = pathlib.Path(out)
    problems = []
    for r in merged.records:
        if not r.tracking_csv:
            continue
        rel = pathlib.PurePath(r.tracking_csv)
        if rel.is_absolute() or '..' in rel.parts:
            problems.append(f'seed {r.seed}: tracking_csv {r.tracking_csv!r} is not inside its folder; not copied')
            continue
        for name in (rel, rel.with_name(rel.stem + '_paths' + rel.suffix)):
            source = merged.sources[r.seed] / name
            try:
                (out / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, out / name)
            except OSError as err:
                problems.append(f'seed {r.seed}: {source}: {err}')
    return problems
