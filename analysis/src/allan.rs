//! Overlapping Allan deviation and noise identification (redundant-IMU seed §5.5–5.6).
