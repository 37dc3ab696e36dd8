//! The figures of a run, computed from its trace: how well the robot stood
//! ([`balance`]) and what a strike did ([`strike`]).

pub mod balance;
pub mod strike;
