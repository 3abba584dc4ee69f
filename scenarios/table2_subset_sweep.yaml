# A quick subset of Table 2 (N in {4, 10} x Ns in {0, 1, 2, 3}).
base: mpc_fullstate_switched.yaml
set: {duration: 3.0}
grid:
  controller.mpc.N: [4, 10]
  controller.mpc.Ns: [0, 1, 2, 3]
pivot: {index: controller.mpc.N, columns: controller.mpc.Ns, value: abs_error_mean_m, scale: 1.0e7, name: table2}
