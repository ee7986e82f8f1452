//! # photonet
//!
//! Force networks of two-dimensional photoelastic granular packings, after Kovalcinova, Goullet &
//! Kondic, "Scaling properties of force networks for compressed particulate systems".
//!
//! The pipeline: images → disks (Hough) → G² per disk → contacts → [frame](photonet_sim::frame)
//! → [analysis] (clusters over force thresholds, S(F̄), φ, f_c, ν, D_f, τ, g(r), g_f(r), Q₆).
//! The simulator in `photonet-sim` writes the same frames, so the analysis runs on both.

pub mod analysis;
pub mod bench;
pub mod cli;
pub mod detect;
pub mod layout;
pub mod picture;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod spatial;
pub mod stress;
pub mod study;
pub mod synthetic;
pub mod units;
pub mod validation;

pub use photonet_sim::frame;
