# Parameters of gcs_web_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # The page is served on loopback only (it can command the aircraft); 0 = any free port,
    # the URL is then on gcs/state (info.url) and in the node's log.
    host: "127.0.0.1"
    port: 8765
    # A base map, where a tile server is reachable: e.g. "http://127.0.0.1:8080/{z}/{x}/{y}.png".
    # Empty = vector layers only (offline first).
    tile_url: ""
    tile_attribution: ""
    # Aircraft positions kept for the track drawn by a page that opens late.
    track_points: 3000
    # Who the page's choices are from (plan_choice.chooser).
    chooser: "gcs_web"
