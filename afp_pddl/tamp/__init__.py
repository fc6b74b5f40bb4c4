"""Task and motion planning: the binding, the bridge to geometry, predictors, the TAMP search and
the geometric verifier."""
