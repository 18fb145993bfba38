"""Minimum-risk 3-D Dubins baseline.

Module: ``baseline`` (CSC candidates, S-turn and spiral extensions, ``dubins_reach``, the one
reachability test that site selection uses). Its compiled pieces are
``aclm_planner.kernels.dubins_csc`` and ``aclm_planner.kernels.dubins_loss``.
"""
