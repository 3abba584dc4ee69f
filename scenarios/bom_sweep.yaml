# The bill of materials of the four-axis pick and place: for its move and its specs (10 um in x-y and in z
# in each dwell), the shortest cycle of every wiring of its four motors to one to four amplifiers (15), with
# the MPC + UKF of the scenario, the same MPC on the plant's state (what a perfect estimator would give) and
# the switched LTI at 5 kHz (and each again behind a 2 kHz current loop); each scale judged on 8 sets of encoder
# zero offsets (each encoder's own, uniform over its code) at payloads 0 and 0.3 kg, the model told 0.15 kg.
#   cosim cycle scenarios/bom_sweep.yaml --out results/bom --workers 2
#   cosim report results/bom
base: scara4_pick_place.yaml
variants:
  mpc_ukf: {}
  mpc_full_state: {controller: {estimator: {kind: full_state, ukf: null}}}
  # the same behind a 2 kHz current loop (tau_amp = 1 / (2 pi 2 kHz) = 80 us) instead of the ideal amplifier
  mpc_full_state_2khz: {controller: {estimator: {kind: full_state, ukf: null}}, plant: {parameters: {tau_amp: 8.0e-5}}}
  lti: {controller: {kind: lti, rate_hz: 5000}}
  # the MPC + UKF and the LTI behind the same current loop
  mpc_ukf_2khz: {plant: {parameters: {tau_amp: 8.0e-5}}}
  lti_2khz: {controller: {kind: lti, rate_hz: 5000}, plant: {parameters: {tau_amp: 8.0e-5}}}
wirings: partitions
cases: {offsets: 8, payloads: [0.0, 0.3]}
scales: {slowest: 1.0, fastest: 0.5, coarse: 6, tolerance: 0.05}
# current-mode amplifiers of 1 A per volt (10 A at the 10 V limit; motors 1-3 then have 0.18 N m/A, motor 4
# 0.032 N m/A), at an assumed 400 (EUR) each, the list price of a 10 A, 48 V single-axis servo drive: put yours
amplifier: {a_per_v: 1.0, price: 400}
