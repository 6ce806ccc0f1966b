# hostile (yaml): a billion-laughs alias bomb whose top is the description
format_version: 1
name: hostile_ik
kind: ik
x-anchors:
  a: &a [x, x, x, x, x, x, x, x, x, x]
  b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
  c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]
  d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]
  e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]
  f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]
  g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f, *f]
  h: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g, *g]
  i: &i [*h, *h, *h, *h, *h, *h, *h, *h, *h, *h]
description: [*i, *i, *i, *i, *i, *i, *i, *i, *i, *i]
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
planners:
  - {id: ik.analytic}
time_limit: 2
seed: 0
ik:
  target: {position: [1.2, 0.6, 0.0], rpy: [0.0, 0.0, 0.0]}
  position_only: true
  current: [1.2, -1.0]
  weights: [2.0, 1.0]
