# How the bill of materials moves with the screw lead and the friction: the MPC on the plant's state (the
# only controller of the study that holds the specs) on five wirings, the range extended to scale 0.4.
#   cosim cycle docs/examples/bom_sensitivity/cycle.yaml --out results/bom_sensitivity --workers 2
base: ../../../scenarios/scara4_pick_place.yaml
set: {controller.estimator: {kind: full_state, ukf: null}}
variants:
  nominal: {}
  # a finer and a coarser ball screw, the controller's model told (a machine builder picks the screw)
  lead_5mm: {plant.parameters.lead: 0.005, controller.model.parameters.lead: 0.005}
  lead_20mm: {plant.parameters.lead: 0.020, controller.model.parameters.lead: 0.020}
  # every Coulomb level three times the nominal one (worn guides, cold grease); the model keeps the nominal
  friction_x3: {plant.parameters: {F_c1: 0.009, F_c2: 0.009, F_c3: 0.015, F_c4: 0.003, F_cz: 15.0}}
wirings: [[[1, 2, 3, 4]], [[1, 2, 4], [3]], [[1, 2], [3, 4]], [[1, 3], [2, 4]], [[1], [2], [3], [4]]]
cases: {offsets: 8, payloads: [0.0, 0.3]}
scales: {slowest: 1.0, fastest: 0.4, coarse: 7, tolerance: 0.05}
amplifier: {a_per_v: 1.0, price: 400}
