"""Benchmarks of inhand against the paper's own procedure and the tools a user would reach for.

`python -m bench [--quick] [--out DIR]` runs every section in one process and reports each
figure as a ratio against a baseline measured in the same run (a machine's speed varies).
Never part of the tests: the micro-benchmarks in bench/test_micro.py run only with
`pytest bench/ --benchmark-only`.
"""
