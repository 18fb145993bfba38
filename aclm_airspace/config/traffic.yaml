# Parameters of traffic_node (aclm_airspace). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Host of dump1090's TCP outputs: this machine only.
    host: "127.0.0.1"
    # SBS-1 BaseStation text port (dump1090: 30003); 0 = off.
    sbs_port: 30003
    # Beast binary port (dump1090: 30005); 0 = off.
    beast_port: 0
    # pymavlink URL of an autopilot link carrying ADSB_VEHICLE ('' = off), e.g. "udpin:127.0.0.1:14560".
    mavlink_url: ""
    # Observation clock: "arrival" (live receivers) or "message" (replays keep the recording's clock).
    stamp: "arrival"
    # Tracks without a position for longer than this are aged out (s).
    max_age_s: 30.0
    # Period of traffic/tracks and traffic/markers (s).
    publish_period_s: 1.0
    # Marker frame: local east/north/up metres about (frame_lat0_deg, frame_lon0_deg); 0, 0 = first track.
    marker_frame_id: "aclm_enu"
    frame_lat0_deg: 0.0
    frame_lon0_deg: 0.0
