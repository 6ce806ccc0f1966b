format_version: 1
name: mobile_potential_discs
kind: mobile_plan
description: >
  Attractive (½kρ²) plus repulsive (½k'(1/ρ − 1/ρ0)²) potential field among convex discs, and the
  rotational variant; neither meets a local minimum here.
planners:
  - {id: mobile.potential, options: {resolution: 0.05}}
  - {id: mobile.potential, options: {resolution: 0.05, rotational: true}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {disc: {center: [4.0, 4.6], radius: 0.8}}
      - {disc: {center: [7.0, 6.2], radius: 0.7}}
  start: [1, 1, 0.78]
  goal: [8.4, 8.4, 0.78]
expected:
  status: solved
