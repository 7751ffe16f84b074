//! Sensor characterisation: Allan deviation, noise identification, calibration (work in progress).
