# Fixed-step classical RK4 with contact switches inside the step (the paper's method).
name: rk4
dt: 1.0e-4      # [s]
