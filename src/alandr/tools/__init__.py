# SPDX-License-Identifier: BSD-3-Clause
"""Command-line tools (benchmarks, evaluation); each module has a main()."""
