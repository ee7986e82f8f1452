//! # photonet-sim
//!
//! The simulator half of photonet: the discrete element compression of the reference paper
//! (Kovalcinova, Goullet & Kondic, "Scaling properties of force networks for compressed
//! particulate systems", §II) and the [`frame`] format that both this crate and the `photonet`
//! analysis read and write.
//!
//! [`params`] holds the system's parameters and units, [`forces`] the contact law, [`integrate`]
//! the Gear predictor–corrector, [`neighbors`] the Verlet list with the contact springs,
//! [`system`] the box of disks and walls, [`protocol`] the compression run with frames,
//! relaxation, checkpoints and blow-up detection; [`render`] the synthetic photoelastic images;
//! [`output`] the folders every command writes whole or not at all, [`memory`] the estimates
//! checked before large allocations.

pub mod forces;
pub mod frame;
pub mod integrate;
pub mod memory;
pub mod neighbors;
pub mod output;
pub mod params;
pub mod protocol;
pub mod render;
pub mod system;
