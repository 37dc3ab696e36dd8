//! The robot-balance seed's static-step and impact analysis (§4.1).
