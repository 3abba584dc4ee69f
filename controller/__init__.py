"""Everything that runs at the controller rate: models, reference, MPC, UKF, LTI.

This package never imports ``cosim`` or fmpy: it could run on the robot's own
computer.
"""

__version__ = "0.1.0"
