name: arm
description: Arm motion planning with OMPL sampling planners, motionkit's RRT-Connect and trajectory optimization.
problems:
  - "arm/*.yaml"
