"""Benchmarks for `ppbr-sim bench`: one module per suite, each exposing `run(args) -> dict`.

Every suite reports ratios against a baseline measured in the same run, never absolute
timing assertions (the machines are shared and noisy).
"""
