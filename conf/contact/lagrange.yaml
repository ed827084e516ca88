# Lagrange multiplier with Kuhn-Tucker conditions (the paper's contact model).
name: lagrange
