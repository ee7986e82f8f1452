//! Cutting one domain into equal parts, each analysed as a system of its own (the experiments of
//! paper §III.F, where only one domain size exists).
//!
//! `n` parts form the grid n_x × n_y = n whose cells are the most nearly square for the domain's
//! aspect ratio (4 → 2×2, 16 → 4×4, 8 → 4×2 on a square, wider side cut more often). A particle
//! belongs to the part that holds its centre (centres outside the domain go to the nearest part);
//! a contact whose ends lie in different parts is dropped from both; each part's domain is its
//! cell, so percolating means connecting the cell's opposite sides, and forces are normalised by
//! the part's own mean. On a side that is one of the frame's walls, a particle touches it when the
//! [`SideRule`] says it touches the wall; on an inner cut, by the rule's tolerance.

use super::network::{side, Network, SideRule};
use super::AnalysisError;
use photonet_sim::frame::{Domain, Frame};

/// The grid (n_x, n_y) with n_x · n_y = `parts` (≥ 1) whose cells are closest to square.
///
/// ```
/// # use photonet::analysis::subdomain::grid_for;
/// # use photonet_sim::frame::Domain;
/// let square = Domain { x0: 0.0, y0: 0.0, x1: 10.0, y1: 10.0 };
/// assert_eq!(grid_for(8, &square), (4, 2));
/// let tall = Domain { x0: 0.0, y0: 0.0, x1: 10.0, y1: 20.0 };
/// assert_eq!(grid_for(8, &tall), (2, 4));
/// ```
pub fn grid_for(parts: usize, domain: &Domain) -> (usize, usize) {
    let aspect = domain.width() / domain.height();
    (1..=parts)
        .filter(|nx| parts % nx == 0)
        .map(|nx| (nx, parts / nx))
        .min_by(|&a, &b| {
            let badness = |(nx, ny): (usize, usize)| (aspect * ny as f64 / nx as f64).ln().abs();
            // A tie (a square cut 8 ways) goes to the grid that cuts the wider side more often.
            let wider_first = |(nx, _): (usize, usize)| if aspect >= 1.0 { nx } else { parts - nx };
            badness(a)
                .total_cmp(&badness(b))
                .then_with(|| wider_first(b).cmp(&wider_first(a)))
        })
        .expect("1 divides every number")
}

/// The parts of a cut frame.
#[derive(Debug)]
pub struct Parts {
    /// The parts that carry force, in the grid's order.
    pub systems: Vec<Network>,
    /// Parts left out because none of their particles carries force (or they hold none): a
    /// loose corner of a packing below jamming has no force network to normalise.
    pub without_force: usize,
}

/// Cuts `frame` into `parts` systems.
pub fn split(frame: &Frame, parts: usize, rule: SideRule) -> Result<Parts, AnalysisError> {
    if parts == 0 {
        return Err(AnalysisError::Empty(
            "a domain cannot be cut into 0 parts".into(),
        ));
    }
    let d = frame.meta.domain;
    let (nx, ny) = grid_for(parts, &d);
    let (w, h) = (d.width() / nx as f64, d.height() / ny as f64);
    let p = &frame.particles;
    let cell = |k: usize| {
        let cx = ((p.x[k] - d.x0) / w).floor().clamp(0.0, (nx - 1) as f64) as usize;
        let cy = ((p.y[k] - d.y0) / h).floor().clamp(0.0, (ny - 1) as f64) as usize;
        cy * nx + cx
    };
    let owner: Vec<usize> = (0..p.len()).map(cell).collect();
    let wall_flags = rule.wall_flags(frame);
    let mut local = vec![0usize; p.len()];
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); parts];
    for (k, &o) in owner.iter().enumerate() {
        local[k] = members[o].len();
        members[o].push(k);
    }
    let mut edges: Vec<Vec<(usize, usize)>> = vec![Vec::new(); parts];
    for (&i, &j) in frame.contacts.i.iter().zip(&frame.contacts.j) {
        if owner[i] == owner[j] {
            edges[owner[i]].push((local[i], local[j]));
        }
    }
    (0..parts)
        .map(|c| {
            let (cx, cy) = (c % nx, c / nx);
            let domain = Domain {
                x0: d.x0 + cx as f64 * w,
                y0: d.y0 + cy as f64 * h,
                x1: d.x0 + (cx + 1) as f64 * w,
                y1: d.y0 + (cy + 1) as f64 * h,
            };
            let pick = |v: &[f64]| members[c].iter().map(|&k| v[k]).collect::<Vec<f64>>();
            let mut net = Network::new(
                pick(&p.x),
                pick(&p.y),
                pick(&p.r),
                &pick(&p.force),
                &edges[c],
                domain,
                rule.tol,
            );
            if let (Ok(net), Some(flags)) = (&mut net, &wall_flags) {
                let outer = [
                    (cx == 0, side::LEFT),
                    (cx + 1 == nx, side::RIGHT),
                    (cy == 0, side::BOTTOM),
                    (cy + 1 == ny, side::TOP),
                ]
                .iter()
                .filter(|(on, _)| *on)
                .fold(0, |m, (_, s)| m | s);
                let mine: Vec<u8> = members[c].iter().map(|&k| flags[k]).collect();
                net.take_wall_sides(&mine, outer);
            }
            net
        })
        .enumerate()
        .try_fold(
            Parts {
                systems: Vec::new(),
                without_force: 0,
            },
            |mut out, (c, net)| {
                match net {
                    Ok(net) => out.systems.push(net),
                    Err(AnalysisError::Empty(_)) => out.without_force += 1,
                    Err(e) => {
                        let (cx, cy) = (c % nx, c / nx);
                        return Err(AnalysisError::Part {
                            part: format!(
                                "part {} of {parts} (column {cx}, row {cy} of {nx}×{ny})",
                                c + 1
                            ),
                            source: Box::new(e),
                        });
                    }
                }
                Ok(out)
            },
        )
}
