"""Gradient-guided search.

Module: ``driver`` (``SearchOptions``, the packed airspace, the resumable search driver
around the numba kernel ``aclm_planner.kernels.search_expand``, path reconstruction).
"""
