# SPDX-License-Identifier: BSD-3-Clause
"""One run of trials over many machines: `run_trials --shard K/N` runs shard K's share of the seeds S..S+T-1 into its
own folder.

Shares are round-robin: seed S+i belongs to shard (i mod N) + 1. Not contiguous blocks, because
  * a seed's shard does not depend on T: the same N with a larger T (more trials later) keeps every finished trial
    in the shard and folder that ran it, so `--resume` continues each shard; blocks would move most seeds;
  * a shard stopped early (a time limit, a preempted node) has finished the first seeds of its share, so the union
    of stopped shards is, like a stopped single run, the start of the range with a ragged end, not N islands;
  * shares differ in size by at most one seed, as equal blocks would.
N > T is allowed: shards K > T have no seeds (they write an empty results.json).

A shard's results.json is a run's, with planned = the size of its share and "shard": {index K, count N, trials T}
among the run settings (first_seed is S).
"""
import re

from alandr.trials.results import trial_seeds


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
