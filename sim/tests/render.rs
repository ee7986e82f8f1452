//! The renderer against closed-form photoelasticity and the camera's geometry.

use photonet_sim::frame::{
    Column, Contacts, Domain, Frame, FrameMeta, Particles, Source, Units, Wall, WallContacts,
};
use photonet_sim::render::camera::{render, Camera};
use photonet_sim::render::optics::{Optics, Polariscope};
use photonet_sim::render::stress::{principal_difference, DiskLoads, Load};
use photonet_sim::render::white_light::WhiteLight;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

/// One disk of diameter `d` at the origin squeezed between a bottom and a top wall by `force`.
fn brazilian(d: f64, force: f64) -> Frame {
    let mut particles = Particles::default();
    particles.push(0, 0.0, 0.0, d / 2.0, 2.0 * force);
    let walls = WallContacts {
        particle: vec![0, 0],
        wall: vec![Wall::Bottom, Wall::Top],
        normal: vec![force, force],
        tangential: vec![0.0, 0.0],
        extra: Vec::new(),
    };
    let domain = Domain {
        x0: -d / 2.0,
        y0: -d / 2.0,
        x1: d / 2.0,
        y1: d / 2.0,
    };
    Frame {
        meta: FrameMeta::new(Source::Sim, Units::Diameters, domain),
        particles,
        contacts: Contacts::default(),
        walls: Some(walls),
    }
}

/// An ideal camera: no blur, noise, leak, background or lighting gradient.
fn ideal(px_per_d: f64, fringe_value: f64) -> Camera {
    Camera {
        px_per_d,
        optics: Optics {
            supersample: 1,
            blur_px: 0.0,
            fringe_value,
            light_leak: 0.0,
            background: 0.0,
            intensity: 1.0,
            ..Camera::DEFAULT.optics
        },
        lighting_gradient: 0.0,
        read_noise: 0.0,
        full_well: 0.0,
        margin: 0.0,
        ..Camera::DEFAULT
    }
}

/// Along the loaded diameter of a Brazilian disk, Δσ(y) = (8F/(πD)) D²/(D² − 4y²), so the image
/// follows I₀ sin²(π Δσ / f_σ).
#[test]
fn brazilian_disk_matches_the_closed_form_along_its_loaded_diameter() {
    let (d, f, f_sigma) = (1.0, 60.0, 20.0);
    // 201 pixels across: the centre of column 100 lies on the loaded diameter.
    let cam = ideal(201.0, f_sigma);
    let image = render(&brazilian(d, f), &cam, 1);
    let col = image.width / 2;
    let mut worst: f64 = 0.0;
    for row in 0..image.height {
        let y = d / 2.0 - (row as f64 + 0.5) / cam.px_per_d;
        if y.abs() > 0.4 * d {
            continue; // the last tenth of a radius next to each contact is steep
        }
        let n = 8.0 * f / (PI * d) * d * d / (d * d - 4.0 * y * y) / f_sigma;
        let expected = (PI * n).sin().powi(2);
        let got = image.polar[row * image.width + col] as f64;
        worst = worst.max((got - expected).abs());
    }
    // f32 intensities of the exact solution: only rounding remains.
    assert!(worst < 1e-5, "largest deviation {worst}");
}

/// Bright fringes (intensity maxima) on the loaded diameter within |y| < 0.38 D.
fn fringes(force: f64) -> usize {
    let cam = ideal(401.0, 20.0);
    let image = render(&brazilian(1.0, force), &cam, 1);
    let col = image.width / 2;
    let line: Vec<f32> = (0..image.height)
        .map(|r| image.polar[r * image.width + col])
        .collect();
    let y = |k: usize| 0.5 - (k as f64 + 0.5) / cam.px_per_d;
    (1..line.len() - 1)
        .filter(|&k| y(k).abs() < 0.38)
        .filter(|&k| line[k] > 0.9 && line[k] >= line[k - 1] && line[k] > line[k + 1])
        .count()
}

/// The predicted count: N runs from N(0) = 8F/(πD f_σ) at the centre to N(0)/(1 − 4·0.38²) at
/// |y| = 0.38 D on each side, and every half-integer N in between is a bright fringe.
fn predicted_fringes(force: f64) -> usize {
    let n0 = 8.0 * force / PI / 20.0;
    let n1 = n0 / (1.0 - 4.0 * 0.38 * 0.38);
    let per_side = ((n1 - 0.5).floor() - (n0 - 0.5).ceil() + 1.0) as usize;
    2 * per_side
}

/// Loads up to F = 40 keep the fringes near |y| = 0.38 D at least 4 pixels apart at 401 px/D.
#[test]
fn fringe_count_grows_with_the_load_as_predicted() {
    for force in [10.0, 20.0, 40.0] {
        let (got, want) = (fringes(force), predicted_fringes(force));
        assert!(
            got.abs_diff(want) <= 1,
            "F = {force}: {got} fringes, predicted {want}"
        );
    }
}

/// `count` equal normal forces evenly round the rim.
fn isotropic(count: usize, force: f64) -> DiskLoads {
    let loads = (0..count)
        .map(|k| {
            let b = 2.0 * PI * k as f64 / count as f64;
            Load {
                angle: b,
                force: [-force * b.cos(), -force * b.sin()],
            }
        })
        .collect();
    DiskLoads { radius: 0.5, loads }
}

#[test]
fn isotropic_load_shows_no_fringes_inside() {
    let disk = isotropic(24, 10.0);
    let diametral = 8.0 * 10.0 / PI; // a single pair of the same forces, at the centre
                                     // Inside R/2 the 24 discrete loads leave Δσ below 10⁻³ of a diametral pair's.
    for k in 0..200 {
        let (r, a) = (0.25 * (k as f64 / 200.0), k as f64 * 0.7);
        let ds = principal_difference(disk.stress([r * a.cos(), r * a.sin()], 0.0));
        assert!(ds < 1e-3 * diametral, "Δσ = {ds} at r = {r}");
    }
    // And the centre is under pressure: σ_xx = σ_yy < 0.
    let s = disk.stress([0.0, 0.0], 0.0);
    assert!(s[0] < 0.0 && (s[0] - s[1]).abs() < 1e-9);
}

/// Random loads with tangential parts, completed by two loads that balance force and torque.
fn balanced(rng: &mut impl Rng) -> DiskLoads {
    let r = 0.5;
    let mut loads: Vec<Load> = (0..3)
        .map(|_| {
            let b = rng.gen_range(0.0..2.0 * PI);
            let (fn_, ft) = (rng.gen_range(1.0..10.0), rng.gen_range(-3.0..3.0));
            let (n, t) = ([-b.cos(), -b.sin()], [-b.sin(), b.cos()]);
            Load {
                angle: b,
                force: [fn_ * n[0] + ft * t[0], fn_ * n[1] + ft * t[1]],
            }
        })
        .collect();
    let (mut fx, mut fy, mut tq) = (0.0, 0.0, 0.0);
    for l in &loads {
        fx += l.force[0];
        fy += l.force[1];
        tq += r * (l.angle.cos() * l.force[1] - l.angle.sin() * l.force[0]);
    }
    // Two loads at angles a, b: a normal force p at a, and a general force (u, v) at b, solve
    // p n_a + (u, v) = −(fx, fy), torque r (cos b v − sin b u) = −tq.
    let (a, b) = (rng.gen_range(0.0..PI), rng.gen_range(PI..2.0 * PI));
    let n_a = [-a.cos(), -a.sin()];
    // u = −fx − p n_ax, v = −fy − p n_ay; torque: r(cos b (−fy − p n_ay) − sin b (−fx − p n_ax)) = −tq
    let k = r * (-b.cos() * n_a[1] + b.sin() * n_a[0]);
    let c = r * (-b.cos() * fy + b.sin() * fx);
    let p = (-tq - c) / k;
    loads.push(Load {
        angle: a,
        force: [p * n_a[0], p * n_a[1]],
    });
    loads.push(Load {
        angle: b,
        force: [-fx - p * n_a[0], -fy - p * n_a[1]],
    });
    DiskLoads { radius: r, loads }
}

#[test]
fn rim_is_traction_free_for_balanced_loads_with_tangential_parts() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let disk = balanced(&mut rng);
        let scale: f64 = disk
            .loads
            .iter()
            .map(|l| l.force[0].hypot(l.force[1]))
            .sum();
        for k in 0..360 {
            let phi = 2.0 * PI * k as f64 / 360.0;
            let near = disk.loads.iter().any(|l| {
                let d = (phi - l.angle).rem_euclid(2.0 * PI);
                d.min(2.0 * PI - d) < 0.05
            });
            if near {
                continue;
            }
            let n = [phi.cos(), phi.sin()];
            let s = disk.stress([0.5 * n[0], 0.5 * n[1]], 0.0);
            let t = [s[0] * n[0] + s[2] * n[1], s[2] * n[0] + s[1] * n[1]];
            assert!(
                t[0].hypot(t[1]) < 1e-9 * scale,
                "traction {t:?} at φ = {phi}"
            );
        }
    }
}

#[test]
fn rotating_the_loads_with_the_disk_rotates_the_stress_difference() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let disk = balanced(&mut rng);
    let turn = 0.7f64;
    let rotated = DiskLoads {
        radius: disk.radius,
        loads: disk
            .loads
            .iter()
            .map(|l| Load {
                angle: l.angle + turn,
                force: [
                    l.force[0] * turn.cos() - l.force[1] * turn.sin(),
                    l.force[0] * turn.sin() + l.force[1] * turn.cos(),
                ],
            })
            .collect(),
    };
    for k in 0..100 {
        let (r, a) = (0.45 * rng.gen::<f64>(), 2.0 * PI * k as f64 / 100.0);
        let p = [r * a.cos(), r * a.sin()];
        let q = [r * (a + turn).cos(), r * (a + turn).sin()];
        let (d0, d1) = (
            principal_difference(disk.stress(p, 0.0)),
            principal_difference(rotated.stress(q, 0.0)),
        );
        assert!((d0 - d1).abs() < 1e-9 * d0.max(1.0));
    }
}

/// One disk of radius 0.45 at (x, y) carrying `force`, without contacts, in a 2 × 2 box.
fn one_disk(x: f64, y: f64, force: f64) -> Frame {
    let mut particles = Particles::default();
    particles.push(0, x, y, 0.45, force);
    let domain = Domain {
        x0: 0.0,
        y0: 0.0,
        x1: 2.0,
        y1: 2.0,
    };
    Frame {
        meta: FrameMeta::new(Source::Sim, Units::Diameters, domain),
        particles,
        contacts: Contacts::default(),
        walls: None,
    }
}

#[test]
fn disks_appear_with_the_right_radius_at_the_right_pixel() {
    let frame = one_disk(1.3, 0.7, 1.0);
    let ideal = ideal(40.0, 50.0);
    let cam = Camera {
        optics: Optics {
            supersample: 4,
            ..ideal.optics
        },
        ..ideal
    };
    // The bright disk's area, radius and centroid, pixels.
    let lit = |image: &photonet_sim::render::camera::Rendered| {
        let (mut count, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for row in 0..image.height {
            for col in 0..image.width {
                let v = image.bright[row * image.width + col] as f64;
                let inside = (v - cam.gap_level) / (cam.disk_level - cam.gap_level);
                count += inside;
                sx += inside * (col as f64 + 0.5);
                sy += inside * (row as f64 + 0.5);
            }
        }
        ((count / PI).sqrt(), sx / count, sy / count)
    };
    let image = render(&frame, &cam, 1);
    let (radius, cx, cy) = lit(&image);
    let truth = &image.truth.particles;
    assert!((radius - 0.45 * 40.0).abs() < 0.05, "radius {radius} px");
    // A face inset by 1.5 px shows 1.5 px smaller, about the same centre.
    let inset = render(
        &frame,
        &Camera {
            face_inset_px: 1.5,
            ..cam
        },
        1,
    );
    let (face, fx, fy) = lit(&inset);
    assert!((face - (0.45 * 40.0 - 1.5)).abs() < 0.05, "face {face} px");
    assert!((fx - cx).abs() < 0.02 && (fy - cy).abs() < 0.02);
    assert!(
        (truth.x[0] - 1.3 * 40.0).abs() < 1e-9 && (truth.y[0] - (2.0 - 0.7) * 40.0).abs() < 1e-9
    );
    assert!(
        (cx - truth.x[0]).abs() < 0.02 && (cy - truth.y[0]).abs() < 0.02,
        "centre ({cx}, {cy}) vs truth ({}, {})",
        truth.x[0],
        truth.y[0]
    );
}

#[test]
fn the_same_seed_gives_the_same_image() {
    let cam = Camera::default();
    let a = render(&brazilian(1.0, 50.0), &cam, 9);
    let b = render(&brazilian(1.0, 50.0), &cam, 9);
    let c = render(&brazilian(1.0, 50.0), &cam, 10);
    assert_eq!(a.polar, b.polar);
    assert_eq!(a.bright, b.bright);
    assert_ne!(a.polar, c.polar, "another seed draws other noise");
}

/// Keeps the last frame a run writes.
struct Last(Option<Frame>);

impl photonet_sim::protocol::Observer for Last {
    fn frame(
        &mut self,
        _index: usize,
        frame: Frame,
    ) -> Result<(), photonet_sim::protocol::SimError> {
        self.0 = Some(frame);
        Ok(())
    }
}

/// Every disk of a compressed and relaxed packing (no contact pulls) is drawn under the forces
/// the simulator put on it: its rim loads, wall contacts included (the walls are rows of disks,
/// touched off their normal), add up to its net contact force.
#[test]
fn the_rim_loads_of_a_simulated_packing_add_up_to_each_disks_net_force() {
    use photonet_sim::params::{NamedSystem, Params};
    let params = Params {
        vc: 0.05,
        rho_end: 0.84,
        relax_every: 1.0,
        ..Params::named(NamedSystem::Reference, 10)
    };
    let mut last = Last(None);
    photonet_sim::protocol::Run::new(params, &[0.84], 3, 0)
        .unwrap()
        .advance(&mut last)
        .unwrap();
    let frame = last.0.unwrap();
    let w = frame.walls.as_ref().unwrap();
    let tilted = (0..w.particle.len())
        .filter(|&k| {
            let p = &frame.particles;
            let i = w.particle[k];
            let (cx, cy) = (&w.extra[0].values[k], &w.extra[1].values[k]);
            let along = match w.wall[k] {
                Wall::Left | Wall::Right => cy - p.y[i],
                Wall::Bottom | Wall::Top => cx - p.x[i],
            };
            along.abs() > 0.1 * p.r[i]
        })
        .count();
    assert!(tilted > 0, "no wall contact off its wall's normal");
    let column = |name: &str| {
        let p = &frame.particles;
        &Column::find(&p.extra, name).unwrap().values
    };
    let (fx, fy) = (column("fx"), column("fy"));
    for (k, disk) in photonet_sim::render::camera::loads(&frame)
        .iter()
        .enumerate()
    {
        let sum = disk
            .loads
            .iter()
            .fold([0.0; 2], |s, l| [s[0] + l.force[0], s[1] + l.force[1]]);
        let scale = 1e-9 * (1.0 + frame.particles.force[k]);
        assert!(
            (sum[0] - fx[k]).abs() < scale && (sum[1] - fy[k]).abs() < scale,
            "disk {k}: loads add up to {sum:?}, net force ({}, {})",
            fx[k],
            fy[k]
        );
    }
}

/// A rim glow adds its level to the polarized image within its width inside each disk's rim and
/// nowhere else: on an unloaded disk of radius 18 px, 1 px inside the rim the image is the
/// leak plus the glow, 4 px inside the leak alone, 1 px outside the background.
#[test]
fn a_rim_glow_brightens_a_ring_inside_each_rim() {
    let frame = one_disk(1.0, 1.0, 0.0);
    let base = ideal(40.0, 50.0);
    let cam = Camera {
        optics: Optics {
            light_leak: 0.1,
            background: 0.02,
            ..base.optics
        },
        rim_glow: 0.5,
        rim_glow_px: 2.0,
        ..base
    };
    let image = render(&frame, &cam, 1);
    let (cx, cy, r) = (image.truth.particles.x[0], image.truth.particles.y[0], 18.0);
    let at = |dx: f64| {
        let (col, row) = ((cx + dx).floor() as usize, cy.floor() as usize);
        image.polar[row * image.width + col] as f64
    };
    let leak = cam.optics.intensity * cam.optics.light_leak;
    assert!(
        (at(r - 1.0) - (at(r - 4.0) + 0.5)).abs() < 1e-6,
        "{}",
        at(r - 1.0)
    );
    assert!((at(r - 4.0) - at(0.0)).abs() < 1e-6);
    assert!((at(r + 1.0) - 0.02).abs() < 1e-6, "{}", at(r + 1.0));
    assert!(at(0.0) >= leak - 1e-6);
}

/// Along the loaded diameter of a Brazilian disk in white light each channel shows its band's
/// mean of the fringes, the outline darkens the rim, and the grey pictures stay as they were.
#[test]
fn a_white_light_photograph_shows_each_channels_fringes_and_leaves_the_grey_pictures_alone() {
    let (d, f, f_sigma) = (1.0, 60.0, 20.0);
    let ideal = ideal(201.0, f_sigma);
    let w = WhiteLight::DEFAULT;
    let cam = Camera {
        optics: Optics {
            polariscope: Polariscope::BrightField,
            background: 0.9,
            ..ideal.optics
        },
        white_light: Some(w),
        // 10 px each side: 221 columns, the centre of column 110 on the loaded diameter.
        margin: 10.0 / 201.0,
        ..ideal
    };
    let image = render(&brazilian(d, f), &cam, 1);
    let [red, green, blue] = image.white.as_ref().expect("a white-light photograph");
    let (width, col) = (image.width, image.width / 2);
    let y_of = |row: usize| d / 2.0 + cam.margin - (row as f64 + 0.5) / cam.px_per_d;
    let mut worst: f64 = 0.0;
    for row in 0..image.height {
        let y = y_of(row);
        if y.abs() > 0.4 * d {
            continue;
        }
        let n = 8.0 * f / (PI * d) * d * d / (d * d - 4.0 * y * y) / f_sigma;
        let expected = w.disk(&cam.optics, n, f64::INFINITY);
        for (c, plane) in [red, green, blue].iter().enumerate() {
            worst = worst.max((plane[row * width + col] as f64 - expected[c]).abs());
        }
    }
    assert!(worst < 1e-5, "largest deviation {worst}");
    // Across the unloaded diameter's end, 1.5 px inside the rim, the soft outline darkens the
    // disk by its factor there; a pixel past the rim shows the lamp through the polarizers.
    let row = image.height / 2;
    let rim_col = (cam.margin * cam.px_per_d + 1.0) as usize;
    let inner_col = rim_col + 4;
    let (at_rim, inside) = (green[row * width + rim_col], green[row * width + inner_col]);
    let n_rim = principal_difference(
        DiskLoads {
            radius: 0.5,
            loads: vec![
                Load {
                    angle: PI / 2.0,
                    force: [0.0, -f],
                },
                Load {
                    angle: -PI / 2.0,
                    force: [0.0, f],
                },
            ],
        }
        .stress(
            [
                (rim_col as f64 + 0.5) / cam.px_per_d - cam.margin - 0.5,
                0.0,
            ],
            0.0,
        ),
    ) / f_sigma;
    let depth = rim_col as f64 + 0.5 - cam.margin * cam.px_per_d;
    let expected_rim = w.disk(&cam.optics, n_rim, depth)[1];
    assert!(w.outline_factor(depth) < 1.0);
    assert!(
        (at_rim as f64 - expected_rim).abs() < 1e-5,
        "{at_rim} {expected_rim} {inside}"
    );
    assert!((red[row * width + 2] as f64 - w.illuminant[0] * 0.9).abs() < 1e-6);
    // The grey pictures of a noisy camera do not change with the white light.
    let noisy = Camera {
        white_light: None,
        ..Camera::DEFAULT
    };
    let with = Camera {
        white_light: Some(w),
        ..noisy
    };
    let (a, b) = (
        render(&brazilian(d, f), &noisy, 7),
        render(&brazilian(d, f), &with, 7),
    );
    assert!(a.white.is_none());
    assert_eq!((a.polar, a.bright), (b.polar, b.bright));
}

#[test]
fn a_texture_varies_the_disks_levels_by_its_amplitude_over_its_correlation_length() {
    // An unloaded disk of radius 135 px at level I = 0.5 in a bright field, textured with
    // a = 0.1 over ℓ = 3 px; ⟨ξ(x) ξ(x + r)⟩ = exp(−r²/(4ℓ²)) gives the central difference
    // ((I(x + 1) − I(x − 1))/2)² the mean a² I² (1 − exp(−1/ℓ²))/2.
    let (a, ell, level) = (0.1, 3.0, 0.5);
    let base = ideal(300.0, 50.0);
    let cam = Camera {
        optics: Optics {
            polariscope: Polariscope::BrightField,
            intensity: level,
            background: 0.3,
            ..base.optics
        },
        texture: a,
        texture_px: ell,
        ..base
    };
    let image = render(&one_disk(1.0, 1.0, 0.0), &cam, 4);
    let (w, centre, r) = (image.width, 300.0, 135.0);
    let at = |col: usize, row: usize| image.polar[row * w + col] as f64;
    let (mut levels, mut squares) = (Vec::new(), Vec::new());
    for row in 1..image.height - 1 {
        for col in 1..w - 1 {
            let d = (col as f64 + 0.5 - centre).hypot(row as f64 + 0.5 - centre);
            if d < 0.8 * r {
                levels.push(at(col, row));
                squares.push(((at(col + 1, row) - at(col - 1, row)) / 2.0).powi(2));
            } else if d > r + 1.0 {
                assert!(
                    (at(col, row) - 0.3).abs() < 1e-6,
                    "the texture stays inside the disks"
                );
            }
        }
    }
    let n = levels.len() as f64;
    let mean = levels.iter().sum::<f64>() / n;
    let spread = (levels.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let gradient = squares.iter().sum::<f64>() / n;
    let predicted = a * a * level * level * (1.0 - (-1.0 / (ell * ell)).exp()) / 2.0;
    assert!((mean - level).abs() < 0.01, "mean level {mean}");
    assert!((spread / (a * level) - 1.0).abs() < 0.2, "spread {spread}");
    assert!(
        (gradient / predicted - 1.0).abs() < 0.2,
        "{gradient} against {predicted}"
    );
    // Without a texture the disk is flat.
    let flat = render(
        &one_disk(1.0, 1.0, 0.0),
        &Camera {
            texture: 0.0,
            ..cam
        },
        4,
    );
    let c = 300 * w + 300;
    assert_eq!(flat.polar[c], flat.polar[c + 7]);
}

#[test]
fn with_parallax_white_light_shows_both_faces_and_the_side_wall_between_them_dark() {
    // An unloaded disk of radius 90 px at (100, 100) px in a 400 × 200 px picture whose
    // parallax centre is (300, 100): k = 0.05 offsets the faces by u = k (c − p₀) = (−10, 0) px,
    // one face centred at (95, 100), the other at (105, 100).
    let w = WhiteLight {
        outline_px: 4.0,
        ..WhiteLight::DEFAULT
    };
    let mut particles = Particles::default();
    particles.push(0, 1.0, 1.0, 0.9, 0.0);
    let frame = Frame {
        meta: FrameMeta::new(
            Source::Sim,
            Units::Diameters,
            Domain {
                x0: 0.0,
                y0: 0.0,
                x1: 4.0,
                y1: 2.0,
            },
        ),
        particles,
        contacts: Contacts::default(),
        walls: None,
    };
    let base = ideal(100.0, 50.0);
    let cam = Camera {
        optics: Optics {
            polariscope: Polariscope::BrightField,
            background: 0.9,
            intensity: 0.8,
            ..base.optics
        },
        white_light: Some(w),
        parallax: 0.05,
        parallax_centre_px: Some([300.0, 100.0]),
        ..base
    };
    let image = render(&frame, &cam, 1);
    let green = &image.white.as_ref().expect("a white-light photograph")[1];
    let at = |col: usize| green[100 * image.width + col] as f64;
    let disk = w.disk(&cam.optics, 0.0, f64::INFINITY)[1];
    let side = w.disk(&cam.optics, 0.0, 0.0)[1];
    let lamp = w.background(&cam.optics)[1];
    // Through both faces at the centre; at x = 182.5 (row 100's centre lies 0.5 px off the
    // disk's) the outline of the nearer face's rim, that of the face at 95, which ends at 185.
    assert!((at(100) - disk).abs() < 1e-5, "{} against {disk}", at(100));
    let outline = w.outline_factor(90.0 - 87.5f64.hypot(0.5));
    assert!((at(182) - outline * disk).abs() < 1e-5, "{}", at(182));
    // Between the faces' rims on the right (185 < x < 195) and on the left (5 < x < 15): the
    // side wall; beyond the silhouette, the lamp.
    for col in [188, 192, 8, 12] {
        assert!((at(col) - side).abs() < 1e-5, "column {col}: {}", at(col));
    }
    assert!((at(197) - lamp).abs() < 1e-5 && (at(3) - lamp).abs() < 1e-5);
    // The polarized picture still shows the mid-plane: the disk ends at 190.
    let polar = |col: usize| image.polar[100 * image.width + col] as f64;
    assert!((polar(188) - polar(100)).abs() < 1e-5 && (polar(192) - 0.9).abs() < 1e-5);
}
