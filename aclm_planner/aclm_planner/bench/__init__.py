"""Benchmark harness ``aclm-bench`` (issue 6).

Modules: ``halton`` (Halton sequence), ``cases`` (initial states sampled in a box and
filtered), ``runner`` (parallel campaign runner), ``result`` (PlanResult -> CaseRecord),
``records`` (the per-case record and ``cases.csv``), ``stats`` (campaign statistics),
``paper`` (the paper's published numbers), ``report`` (``report.md``), ``plots`` (PNGs),
``cli`` (the command); ``flight_phases`` (a scripted normal-flight autopilot for the JSBSim
C182) and ``engine_out`` (the engine-out detection benchmark: cases, runner, statistics).
"""
