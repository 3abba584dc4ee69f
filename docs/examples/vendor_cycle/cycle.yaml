# The shortest cycle of the four-axis pick and place on a vendor's FMU, beside the built-in plant.
# The vendor variant is the built-in plant built with other names and angles in degrees
# (cosim build-fmu --model scara4 --variant vendor-demo), loaded through a mapping as a vendor's would be:
# for your own, give plant.fmu its path (relative to the base scenario's folder) and map its names.
#   cosim cycle docs/examples/vendor_cycle/cycle.yaml --out results/vendor_cycle --workers 2
base: ../../../scenarios/scara4_pick_place.yaml
variants:
  builtin: {}
  vendor:
    plant:
      fmu: builtin:vendor-demo
      variables:
        u1: Amp.cmd1
        u2: Amp.cmd2
        theta1: Arm.q1
        theta2: Arm.q2
        theta_m1: Motor1.phi
        theta_m2: Motor2.phi
        dtheta1: Arm.qd1
        dtheta2: Arm.qd2
        dtheta_m1: Motor1.w
        dtheta_m2: Motor2.w
        u3: Amp.cmd3
        u4: Amp.cmd4
        z: Lift.z
        psi: Wrist.q
        theta_m3: Motor3.phi
        theta_m4: Motor4.phi
        dz: Lift.v
        dpsi: Wrist.qd
        dtheta_m3: Motor3.w
        dtheta_m4: Motor4.w
wirings: [[[1, 2], [3, 4]]]
cases: {offsets: 8, payloads: [0.0, 0.3]}
scales: {slowest: 1.0, fastest: 0.5, coarse: 6, tolerance: 0.05}
