# The bundled 12-bit MPC + UKF on the offset sweep's 16 encoder offsets, without and with the standstill
# dither at amplitudes from 0.15 to 0.7 V (docs/controllers.md, the standstill dither).
#   cosim sweep docs/examples/dither/offsets.yaml --out results/dither_offsets --workers 2
base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
variants:
  none: {}
  dither_0.15:
    controller.mpc.dither_V: 0.15
  dither_0.2:
    controller.mpc.dither_V: 0.2
  dither_0.25:
    controller.mpc.dither_V: 0.25
  dither_0.3:
    controller.mpc.dither_V: 0.3
  dither_0.4:
    controller.mpc.dither_V: 0.4
  dither_0.5:
    controller.mpc.dither_V: 0.5
  dither_0.7:
    controller.mpc.dither_V: 0.7
grid:
  sensors.zero_offset_rad:
  - 0.0
  - 9.58738e-05
  - 0.0001917476
  - 0.0002876214
  - 0.0003834952
  - 0.000479369
  - 0.0005752428
  - 0.0006711166
  - 0.0007669904
  - 0.0008628642
  - 0.000958738
  - 0.001054612
  - 0.001150486
  - 0.001246359
  - 0.001342233
  - 0.001438107
