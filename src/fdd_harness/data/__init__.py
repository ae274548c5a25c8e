"""Data files of the package (the estimator model parameters)."""
