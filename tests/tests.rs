//! photonet's one integration test binary.

mod bad_input;
mod cli;
mod clusters;
mod detect;
mod fuzz;
mod percolation;
mod reliability;
mod util;
