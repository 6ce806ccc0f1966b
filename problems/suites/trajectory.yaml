name: trajectory
description: Trajectory generation and time parameterization problems (polynomials, LSPB, Ruckig, TOPP-RA).
problems:
  - "trajectory/*.yaml"
