"""Benchmarks (``make bench``): accuracy against cost, written to ``benchmarks/results/``.

Ratios are measured side by side in one run; absolute times depend on the machine, which is
named in each report.
"""
