# One-sided spring-damper (penalty), after Collina & Bruni (2002).
name: penalty
stiffness: 50000.0   # [N/m] k_p (assumed; Collina & Bruni use O(10^4-10^5) N/m)
damping: 0.0         # [N s/m] c_p; > 0 needs catenary.dynamics.m_c > 0
