"""Live traffic: ADS-B in, the traffic picture, and its prediction (no ROS imports).

Modules:

* ``tracks`` (Observation, Track, TrackTable: merge, plausibility, age-out, drop counts);
* decoders: ``beast`` (Mode-S Beast framing, TCP 30005), ``modes`` (DF17/18 via pyModeS, CPR
  pairs), ``sbs`` (SBS-1 BaseStation text, TCP 30003), ``adsb_vehicle`` (MAVLink ADSB_VEHICLE);
* ``snapshot`` (the ``traffic/tracks`` message and snapshot files), ``synthetic`` (intruders
  placed to meet a path: crossing, head-on, same final);
* ``feeds`` (dump1090 TCP and MAVLink ADSB_VEHICLE readers in threads), ``replay``
  (``aclm-adsb-replay``: a recording served as SBS, Beast or ADSB_VEHICLE at N x speed);
* ``prediction`` (TrafficPicture: constant-velocity prediction with growing uncertainty,
  SeparationMinima, the separation of a path).
"""
