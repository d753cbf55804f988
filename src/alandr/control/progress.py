# SPDX-License-Identifier: BSD-3-Clause
"""Progress monitor: fails when a decreasing measure of what is left to do stops decreasing."""


class ProgressMonitor:
    """Call update(time, value) with a value that should decrease (e.g. distance remaining); returns None while
    it dropped by at least min_progress within the last timeout seconds, else a reason string.

    >>> m = ProgressMonitor(timeout_s=5.0, min_progress=0.05)
    >>> m.update(0.0, 2.0), m.update(4.0, 1.99), m.update(4.5, 1.9), m.update(9.0, 1.89)
    (None, None, None, None)
    >>> m.update(9.6, 1.88)
    'no progress for 5.0 s: remaining stayed at 1.88 (best 1.90 at t = 4.5 s)'
    """

    def __init__(self, timeout_s, min_progress, what='remaining'):
        if not timeout_s > 0.0 or not min_progress >= 0.0:
            raise ValueError(f'progress timeout must be > 0 and min_progress >= 0, got {timeout_s!r}, '
                             f'{min_progress!r}')
        self.timeout_s = float(timeout_s)
        self.min_progress = float(min_progress)
        self.what = what
        self.best = None
        self.best_time = None

    def reset(self):
        self.best = None
        self.best_time = None

    def update(self, time, value):
        if self.best is None or value <= self.best - self.min_progress or time < self.best_time:
            self.best, self.best_time = value, time
            return None
        if time - self.best_time > self.timeout_s:
            return (f'no progress for {self.timeout_s:.1f} s: {self.what} stayed at {value:.2f} '
                    f'(best {self.best:.2f} at t = {self.best_time:.1f} s)')
        return None
