"""Environment of the built-in vehicle: wind (mean, Dryden turbulence, gust), GPS, IMU, estimator."""
