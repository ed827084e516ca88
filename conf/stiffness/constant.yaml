# Constant stiffness (limit case, test-rig style studies).
name: constant
k0: 3000.0       # [N/m] assumed
