"""Benchmark harness ``aclm-bench`` (issue 6): Halton cases, parallel runner, summary, report, plots."""
