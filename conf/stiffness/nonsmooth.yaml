# Nonsmooth stiffness k(x) = mu / uplift(x) from the catenary equations (Table 1).
name: nonsmooth
load: 100.0      # [N] mu, the point load of the stiffness computation (assumed; small-load regime)
points: 501      # positions over the span (or a list of positions [m])
span_index: null # null: the centre span
