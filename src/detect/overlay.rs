//! The overlay picture: what was detected, drawn on the detection image, to check by eye.

use super::contacts::Contact;
use super::disks::{Detection, Rejection};
use crate::frame::Domain;
use crate::picture::GreyImage;
use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_hollow_circle_mut, draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;

/// Kept disks.
const KEPT: Rgb<u8> = Rgb([40, 220, 60]);
/// Kept disks cut by the image edge.
const EDGE: Rgb<u8> = Rgb([250, 210, 0]);
/// Disks outside the packing or the region of interest.
const OUTSIDE: Rgb<u8> = Rgb([80, 140, 255]);
/// Contacts (centre to centre).
const CONTACT: Rgb<u8> = Rgb([0, 230, 230]);
/// The packing's domain.
const DOMAIN: Rgb<u8> = Rgb([255, 255, 255]);

/// The overlay: the grey `image` with kept disks in green (yellow when cut by the edge), disks
/// outside the packing in blue, contacts as cyan centre lines, the domain as a white
/// rectangle. The other circles left out (weak rims, duplicates, overlaps: mostly candidates
/// in the gaps) would hide the picture; `rejected.csv` lists them.
pub fn draw(
    image: &GreyImage,
    detection: &Detection,
    contacts: &[Contact],
    domain: &Domain,
) -> RgbImage {
    let mut out = RgbImage::from_fn(image.width as u32, image.height as u32, |c, r| {
        let v = image.data[r as usize * image.width + c as usize];
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        Rgb([g, g, g])
    });
    let thick = (image.width.max(image.height) / 1500).max(1) as i32;
    let ring = |out: &mut RgbImage, x: f64, y: f64, r: f64, colour: Rgb<u8>| {
        for t in 0..thick {
            let radius = (r.round() as i32 - t).max(1);
            draw_hollow_circle_mut(out, (x.round() as i32, y.round() as i32), radius, colour);
        }
    };
    for c in contacts {
        let (a, b) = (detection.disks[c.i].circle, detection.disks[c.j].circle);
        draw_line_segment_mut(
            &mut out,
            (a.x as f32, a.y as f32),
            (b.x as f32, b.y as f32),
            CONTACT,
        );
    }
    for d in &detection.disks {
        let colour = if d.edge { EDGE } else { KEPT };
        ring(&mut out, d.circle.x, d.circle.y, d.circle.r, colour);
    }
    for r in &detection.rejected {
        let colour = match r.reason {
            Rejection::WeakRim | Rejection::Duplicate | Rejection::Overlap | Rejection::Opaque => {
                continue
            }
            Rejection::Outside => OUTSIDE,
        };
        ring(&mut out, r.circle.x, r.circle.y, r.circle.r, colour);
    }
    let (w, h) = (
        domain.width().round() as u32,
        domain.height().round() as u32,
    );
    if w > 0 && h > 0 {
        draw_hollow_rect_mut(
            &mut out,
            Rect::at(domain.x0.round() as i32, domain.y0.round() as i32).of_size(w, h),
            DOMAIN,
        );
    }
    out
}
