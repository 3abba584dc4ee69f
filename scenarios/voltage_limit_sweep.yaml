# Where the switch horizon starts to matter: the shared amplifier's limit in {1.5, 1.6, 1.8, 2, 3, 5, 10} V,
# set in the plant and in the controller's model alike, at N = 10, Ns in {0, 1, 3, 10}; state feedback.
#   cosim sweep scenarios/voltage_limit_sweep.yaml --out results/voltage_limit
#   python benchmarks/voltage_limit_figure.py results/voltage_limit   (figure and table)
base: mpc_fullstate_switched.yaml
set: {duration: 3.0, controller.mpc.N: 10}
variants:
  u1.5: {plant: {parameters: {u_m: -1.5, u_M: 1.5}}, controller: {model: {parameters: {u_m: -1.5, u_M: 1.5}}}}
  u1.6: {plant: {parameters: {u_m: -1.6, u_M: 1.6}}, controller: {model: {parameters: {u_m: -1.6, u_M: 1.6}}}}
  u1.8: {plant: {parameters: {u_m: -1.8, u_M: 1.8}}, controller: {model: {parameters: {u_m: -1.8, u_M: 1.8}}}}
  u2: {plant: {parameters: {u_m: -2.0, u_M: 2.0}}, controller: {model: {parameters: {u_m: -2.0, u_M: 2.0}}}}
  u3: {plant: {parameters: {u_m: -3.0, u_M: 3.0}}, controller: {model: {parameters: {u_m: -3.0, u_M: 3.0}}}}
  u5: {plant: {parameters: {u_m: -5.0, u_M: 5.0}}, controller: {model: {parameters: {u_m: -5.0, u_M: 5.0}}}}
  u10: {plant: {parameters: {u_m: -10.0, u_M: 10.0}}, controller: {model: {parameters: {u_m: -10.0, u_M: 10.0}}}}
grid:
  controller.mpc.Ns: [0, 1, 3, 10]
