"""Gradient-guided search.

Modules: ``driver`` (``SearchOptions``, the packed airspace, the resumable search driver
around the numba kernel ``aclm_planner.kernels.search_expand``, path reconstruction);
``completion`` (which tree nodes to complete by a Dubins path when a tree found no goal).
"""
