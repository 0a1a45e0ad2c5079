"""Benchmarks of feeder_model against the baselines a user would otherwise use (not tests).

Run them all with ``scripts/bench.sh`` (or ``.venv/bin/python bench/run_all.py``).
"""
