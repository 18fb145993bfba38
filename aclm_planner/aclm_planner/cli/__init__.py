"""Command-line tools: ``plan`` (``aclm-plan``), ``sites`` (``aclm-sites``), ``fly`` (``aclm-fly``),
``coverage`` (``aclm-coverage``).

``aclm-bench`` lives with its harness in ``aclm_planner.bench.cli``.
"""
