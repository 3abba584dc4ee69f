# The paper's Table 2 where the switch horizon matters: the amplifier limited to +-1.5 V (bounds active),
# state feedback, switching on; one run per cell.
#   cosim sweep scenarios/table2_tight_sweep.yaml --out results/table2_tight
base: mpc_fullstate_switched_tight.yaml
set: {duration: 3.0}
grid:
  controller.mpc.N: [1, 4, 7, 10, 15]
  controller.mpc.Ns: [0, 1, 2, 3, 5, 7, 10]
where: "controller.mpc.Ns <= controller.mpc.N"
pivot: {index: controller.mpc.N, columns: controller.mpc.Ns, value: abs_error_mean_m, scale: 1.0e7, name: table2_tight}
