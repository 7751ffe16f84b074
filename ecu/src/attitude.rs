//! Attitude from a still or moving IMU: the quaternion KF of thesis Section 4 (work in progress).
