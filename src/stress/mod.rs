//! Photoelastic stress measures read off images: the [`g2`] gradient-squared per disk, its
//! [`shares`] among the disk's contacts, the [`calibration`] of a force measure built from
//! them against known forces, and the [`inversion`] of each disk's fringe pattern into its
//! contact forces.

pub mod calibration;
pub mod g2;
pub mod inversion;
pub mod shares;
