# The paper's Table 2: mean absolute error over N x Ns, state feedback, switching on.
#   cosim sweep scenarios/table2_sweep.yaml --out results/table2
base: mpc_fullstate_switched.yaml
set: {duration: 3.0}
grid:
  controller.mpc.N: [1, 4, 7, 10, 15]
  controller.mpc.Ns: [0, 1, 2, 3, 5, 7, 10]
where: "controller.mpc.Ns <= controller.mpc.N"
pivot: {index: controller.mpc.N, columns: controller.mpc.Ns, value: abs_error_mean_m, scale: 1.0e7, name: table2}
