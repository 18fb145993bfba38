# Embedded scenario "paris" (Paris, France): the first region built from real ADS-B, by the same
# pipeline a user runs on their own recording. Paths are relative to this folder, except
# "adsb:<file>": a public recording found in $ACLM_ADSB_DIR (default <repo>/../shared/adsb) or in
# the download cache filled by `aclm-airspace fetch-adsb` (never copied into the repository).
# Compiled on first use and cached (see aclm_airspace.scenario).
name: paris
description: >-
  Paris area (LFPG, LFPB, LFPO). Traffic measured from three hours of real OpenSky ADS-B state vectors
  (2021-10-07 12:00-15:00 UTC); P 23 authored from published facts (approximate); no helicopter routes and
  no population layer (absent); landing sites from OurAirports.
region: {lat_min_deg: 48.35, lat_max_deg: 49.35, lon_min_deg: 1.75, lon_max_deg: 3.25, alt_max_ft: 10000.0}
weights: {kappa: 0.5, corridor: 0.25, nofly: 0.25}   # as dc; the corridor term is 0 here (layer absent)
d_max_ft: 500.0
traffic:
  format: state_vectors
  paths: ["adsb:quickstart.json.gz"]
  shape: [30, 30, 10]          # cells ~2 NM x 2 NM x 1000 ft, as dc and the paper
  d_step_ft: 100.0
  max_gap_s: 300.0             # a track is split where no position came for 5 min
  max_speed_kt: 800.0          # a point implying more from the previous kept one is a bad decode
  max_position_age_s: 15.0     # used when the file has a last-position column (this one has none)
  provenance: measured
  detail: >-
    Measured: OpenSky ADS-B state vectors shipped as sample data by the traffic package (2.13, MIT;
    traffic/data/samples/collections/quickstart.json.gz, SHA-1 4c95906f), 2021-10-07 12:00-15:00 UTC,
    arrivals and departures of LFPG, LFPO and LFPB. Altitude is barometric (pressure altitude, feet),
    used as MSL. Ground points (onground) and stale points (position repeated from the previous
    record of the aircraft, or time not advancing) are dropped before the 100-ft resampling; three
    hours of one afternoon, so the grid is one sample of the flows, not an average.
airspace:
  - {format: geojson, path: prohibited.geojson, role: nofly, provenance: authored-approximate,
     detail: "LF-P 23 Paris, surface to 6500 ft AMSL (published limit); lateral limit drawn by the project as the convex hull of the city limits incl. the two bois, a superset of the published area within the former fortifications; no other prohibited area is authored (none inside the region was found in the published sources available here; the nearest nuclear-site P zone, Nogent-sur-Seine, is outside it)"}
  - {format: none, role: corridor, provenance: absent,
     detail: "Paris helicopter routes are published on the official helicopter chart, which ACLM could not source here; no corridor layer (Xi_u = 0 everywhere)"}
heatmaps:
  target_bound: 0.25
  dalt_ft: 50.0
  max_nodes: 1.2e7
population:
  format: none
  cell_deg: 0.05
  provenance: absent
  detail: "no population source for France ships with a registry package used by ACLM; eta = 0 everywhere, so sigma_g is 0 on this scenario"
sites:
  source: ourairports
  bbox: [48.35, 49.35, 1.75, 3.25]
  filters: {types: [large_airport, medium_airport, small_airport], min_runway_length_ft: 1800, surfaces: [ASP, CON, ASPH, CONC, asphalt, concrete], closed: false}
  provenance: measured
  detail: "OurAirports runways.csv (ourairports package) filtered to the region bbox; site library builds the runway ends"
