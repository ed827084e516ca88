# Adaptive reference: scipy solve_ivp DOP853 with event location (slow; checks RK4).
name: reference
dt: 1.0e-4      # [s] sampling interval of the output
rtol: 1.0e-10
atol: 1.0e-13
