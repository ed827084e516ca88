# Primary config of every catstudy command. Groups: one folder each under conf/.
defaults:
  - catstudy_schema
  - catenary: manabe_simple
  - pantograph: manabe_2dof
  - stiffness: nonsmooth
  - contact: lagrange
  - solver: rk4
  - sweep: quick
  - model: null
  - optimize: null
  - experiment: null
  - _self_

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}
