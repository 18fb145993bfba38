# Parameters of gcs_web_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # The page is served on loopback only (it can command the aircraft), to its own origin with the
    # token made at each start: open the URL on gcs/state (info.url) or in the node's log,
    # http://127.0.0.1:PORT/?token=... . 0 = any free port (no fixed port for a hostile page to aim at).
    host: "127.0.0.1"
    port: 0
    # A base map, where a tile server is reachable: e.g. "http://127.0.0.1:8080/{z}/{x}/{y}.png".
    # Empty = vector layers only (offline first).
    tile_url: ""
    tile_attribution: ""
    # Aircraft positions kept for the track drawn by a page that opens late.
    track_points: 3000
    # Who the page's choices are from (plan_choice.chooser).
    chooser: "gcs_web"
    # The page's "Declare engine failure" button: seconds to confirm it after the first click, and
    # seconds after a sent emergency/request during which another is not sent.
    emergency_confirm_s: 5.0
    emergency_dedup_s: 5.0
