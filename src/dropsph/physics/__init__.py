"""Physical models of dropsph, one module each; every function computes rates from arrays."""
