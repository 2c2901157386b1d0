//! Vehicle-independent control laws, written once for every vehicle: each vehicle's
//! controller module maps their output to its own forces.

pub mod pid;
