# How the bill of materials moves with the payload: the study's five wirings with payloads of 0 to 0.6 kg,
# the model told 0.3 kg (twice the bundled range), the MPC on the plant's state.
#   cosim cycle docs/examples/bom_sensitivity/payload.yaml --out results/bom_payload --workers 2
base: ../../../scenarios/scara4_pick_place.yaml
set: {controller.estimator: {kind: full_state, ukf: null}, controller.model.parameters.M_L: 0.3}
wirings: [[[1, 2, 3, 4]], [[1, 2, 4], [3]], [[1, 2], [3, 4]], [[1, 3], [2, 4]], [[1], [2], [3], [4]]]
cases: {offsets: 8, payloads: [0.0, 0.6]}
scales: {slowest: 1.0, fastest: 0.4, coarse: 7, tolerance: 0.05}
amplifier: {a_per_v: 1.0, price: 400}
