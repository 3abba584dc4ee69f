# The best two-amplifier wiring of scenarios/bom_sweep.yaml (the MPC on the plant's state, the lift alone) at the
# study's answer (scale 0.5) and 20 % shorter (0.4), at 8 sets of encoder offsets the study did not use (drawn
# per encoder over its code, seed 777) and payloads 0 and 0.3 kg.
#   cosim sweep docs/examples/bom_check.yaml --out results/bom_check --workers 2
base: ../../scenarios/scara4_pick_place.yaml
grid:
  plant.parameters.M_L:
  - 0.0
  - 0.3
  sensors.zero_offset_rad:
  - - 0.0009374063481321877
    - 0.0005872332950354562
    - 5.753104108845069e-05
    - 9.237995354171877e-05
  - - 0.0006870177799383738
    - 0.00127734471916919
    - 6.975404073043467e-06
    - 3.12283534115881e-05
  - - 0.0007063583922250123
    - 0.00113231019178462
    - 4.6082176968764326e-05
    - 5.514394975151492e-05
  - - 0.000578204014168937
    - 0.0015135196030217147
    - 9.309722062844456e-05
    - 6.250301288637077e-05
  - - 0.001336094230044964
    - 0.000704587787332626
    - 2.3314430153513467e-05
    - 2.274940336845457e-05
  - - 0.0008188380046695345
    - 0.000479861363688106
    - 1.777523903105104e-05
    - 2.3937434069071632e-05
  - - 0.0008742765432369342
    - 0.0001116462662052266
    - 7.471337725911293e-05
    - 1.0123024952679594e-05
  - - 0.0005032061030164824
    - 0.0005960784573828562
    - 7.587529232504076e-05
    - 7.412619381715811e-05
  trajectory.time_scale:
  - 0.5
  - 0.4
set:
  controller.amplifiers:
  - - 1
    - 2
    - 4
  - - 3
  controller.estimator:
    kind: full_state
    ukf: null
