# Smooth stiffness, Eq. 10, fitted to kmax and kmin of the nonsmooth table of the
# catenary, unless k_max/k_min (or k0/alpha) are given, in which case no catenary is computed.
name: smooth
load: 100.0      # [N] as for the nonsmooth table it is fitted to
points: 501
span_index: null
k_max: null      # [N/m]
k_min: null      # [N/m]
k0: null         # [N/m]
alpha: null      # [-]
