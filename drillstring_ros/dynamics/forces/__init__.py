"""The nonlinear forces of the string: the finite-strain, fluid and contact element forces
(a C element loop), and the projections between modal and nodal coordinates (C few-row
products, loaded by ``native``)."""
