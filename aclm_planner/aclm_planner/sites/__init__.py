"""Landing sites.

Modules: ``runways`` (the runway-end database: OurAirports or the reference
``landing_sites.bin``), ``approach`` (the approach fix s_N, 1 NM out on the centreline),
``selection`` (reachability via ``dubins_reach``, headwind, the utility ranking).
"""
