name: ik
description: Inverse kinematics problems of the library (closed-form, numeric and NLP solvers, cost-weighted choice).
problems:
  - "ik/*.yaml"
