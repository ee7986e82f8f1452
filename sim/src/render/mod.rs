//! Synthetic photoelastic images of a frame: the [`stress`] in every disk from its contact
//! forces, the circular polariscope's intensity ([`optics`]), and a [`camera`] model (scale,
//! supersampling, blur, lighting, noise, bit depth), and a colour camera's view in [`white_light`].
//!
//! A diametral pair of forces F on a disk of diameter D gives the fringe order N = 8F/(π D f_σ)
//! at its centre (f_σ in the frame's force per length).
//!
//! Image geometry: `px_per_d` pixels per frame length unit; the image covers the frame's domain
//! plus `margin` on every side; pixel (col, row) covers [col, col + 1) × [row, row + 1) in pixel
//! coordinates with its centre at (col + ½, row + ½); x_px = (x − x_min) · s and y_px = (y_max − y) · s,
//! so image rows run *down* while the frame's y runs up. The truth frame is written in these pixel
//! coordinates.

pub mod camera;
pub mod optics;
pub mod stress;
pub mod white_light;
