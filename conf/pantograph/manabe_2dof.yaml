# 2-dof pantograph of Manabe & Fujii (1989), as given in the paper, Section 3.
name: manabe_2dof
m1: 6.5          # [kg] head
c1: 120.0        # [N s/m]
k1: 39000.0      # [N/m]
m2: 8.5          # [kg] frame
c2: 30.0         # [N s/m]
k2: 0.0          # [N/m]
F2: 54.0         # [N] static uplift on the frame
F1: 0.0          # [N] aerodynamic force on the head (paper: disregarded)
F2_amplitude: 0.0  # [N] harmonic part of the frame force (test rig); 0 in the paper
F2_frequency: 0.0  # [Hz]
provenance:
  all: Lopez-Garcia, Carnicero & Marono (2007), Section 3, after Manabe & Fujii (1989)
