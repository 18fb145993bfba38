# Cessna 182, engine out, as used by the GGS-ACLM paper (Tekaslan & Atkins).
# Format: see README.md in this folder and the docstring of aclm_planner.glide.aircraft.
name: c182_paper
description: >-
  Cessna 182 engine-out glide performance of the GGS-ACLM paper: clean drag polar of the
  authors' c182.dat, speeds inferred from the reference tables.
provenance: >-
  ../shared/ggs_aclm/c182.dat fields 1-5 and 9 (mass, S, CD0, k, bank limit); v_bg from its
  "Init Sp" 41.1556 m/s; v_FE from the table name gamma_straight_100kts.dat; v* = (v_bg+v_FE)/2
  = 90 kt = cfg AIRSPEED; R = cfg TURN_RAD; gamma_T = cfg GAMMA_OPT_TURN (docs/ALGORITHM.md 2.1, 0.1).
mass_kg: 1202.019781          # 2650 lb gross
wing_area_m2: 16.1651         # 174 ft^2
cd0: 0.027                    # zero-lift drag coefficient, clean
k_induced: 0.047484           # induced-drag factor, C_D = cd0 + k C_L^2  -> (L/D)max = 13.96
v_bg_kt: 80.0                 # best-glide airspeed (TAS)
v_fe_kt: 100.0                # max flap-extended speed: steepest admissible glide
v_ref_kt: 90.0                # reference airspeed v* used for search legs and turns
turn_radius_ft: 3000.0        # ground turn radius R of every planned turn
bank_limit_deg: 45.0          # c182.dat Phi_Max
gamma_turn_nominal_deg: 4.55  # gamma_T: nominal turn glide angle of the planner heuristics
density_altitude_ft: 0.0      # ISA density altitude at which the polar is evaluated
