//! Photoelastic stress measures read off images: the [`g2`] gradient-squared per disk, its
//! [`shares`] among the disk's contacts, and the [`calibration`] of a force measure built from
//! them against known forces.

pub mod calibration;
pub mod g2;
pub mod shares;
