//! Scoring the image pipeline on real photographs (`photonet bench photos`): a `cases.csv` lists
//! each photo, the arguments a user would give `photonet detect`, and a reference (disk centres
//! and radii, and for PeGS outputs its contacts, G² and fitted forces). A reference disk is found
//! when a detected centre lies within 0.25 r of it and the radii agree within 20%.

use crate::frame::{Column, Frame};
use crate::stress::calibration::spearman;
use serde::Deserialize;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Why a case or its reference cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum PhotoError {
    /// A file could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

fn read_error(path: &Path, message: impl ToString) -> PhotoError {
    PhotoError::Read {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// One row of `cases.csv`.
#[derive(Clone, Debug, Deserialize)]
pub struct PhotoCase {
    /// Short name.
    pub name: String,
    /// The photo, relative to the folder of `cases.csv`.
    pub image: String,
    /// The reference file, relative to the same folder (empty: none).
    pub reference: String,
    /// `centres` (x, y, r columns), `pegs` (PeGS particle and contact CSVs) or `none`.
    pub reference_kind: String,
    /// Column of x: a header name or a 0-based index.
    pub x_col: String,
    /// Column of y.
    pub y_col: String,
    /// Column of r.
    pub r_col: String,
    /// `photonet detect` arguments, separated by spaces.
    pub args: String,
}

/// Reads `cases.csv`.
pub fn read_cases(path: &Path) -> Result<Vec<PhotoCase>, PhotoError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| read_error(path, e))?;
    reader
        .deserialize()
        .enumerate()
        .map(|(k, row)| row.map_err(|e| read_error(path, format!("row {}: {e}", k + 2))))
        .collect()
}

/// A reference disk (pixels) with what else the reference knows of it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RefDisk {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub r: f64,
    /// The reference's id (PeGS), for its contact list.
    pub id: Option<i64>,
    /// The reference's G² (PeGS `g2`).
    pub g2: Option<f64>,
    /// The reference's fitted total force: for PeGS the sum of the magnitudes of the disk's
    /// fitted contact forces (`force_N` of its `_contacts.csv`, walls included), where the file
    /// gives them. Not PeGS's `f` column: in the development set's files `f` is `g2` times one
    /// constant per file, its G² calibration.
    pub force: Option<f64>,
}

/// A reference: disks and, for PeGS, contacts between reference disks (indices).
#[derive(Clone, Debug, Default)]
pub struct Reference {
    /// Disks.
    pub disks: Vec<RefDisk>,
    /// Contacts (smaller index first), when the reference lists them.
    pub contacts: Option<HashSet<(usize, usize)>>,
    /// The material's fringe value (N/m) and the picture's scale (pixels per metre), when the
    /// reference gives them (PeGS `fsigma`, and `r_px` over `rm_m`).
    pub fringe: Option<(f64, f64)>,
    /// The reference's own two sides' disagreement, where it fits each contact from both disks
    /// (PeGS lists a contact once per disk): as [`PhotoScore::two_sided`].
    pub two_sided: Option<f64>,
    /// The reference's forces against themselves: Spearman, over the disks with contacts fitted
    /// from both sides, of each disk's sum of |fn| as fitted on it against the sum of the same
    /// contacts' |fn| as fitted on its neighbours. It bounds the rank any method's forces can
    /// reach against the reference.
    pub self_force_rank: Option<f64>,
}

/// Splits a line of a comma, tab or space separated table.
fn fields(line: &str) -> Vec<&str> {
    line.split([',', '\t', ' '])
        .map(str::trim)
        .filter(|f| !f.is_empty())
        .collect()
}

/// A table of numbers: its header (empty when the first line is numeric) and rows.
fn read_table(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), PhotoError> {
    let text = std::fs::read_to_string(path).map_err(|e| read_error(path, e))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty()).peekable();
    let first = lines.peek().copied().unwrap_or_default();
    let header: Vec<String> = if fields(first).iter().all(|f| f.parse::<f64>().is_ok()) {
        Vec::new()
    } else {
        lines.next();
        fields(first).iter().map(|s| s.to_string()).collect()
    };
    let rows = lines
        .enumerate()
        .map(|(k, line)| {
            fields(line)
                .iter()
                .map(|f| {
                    f.parse::<f64>().map_err(|_| {
                        read_error(path, format!("line {}: `{f}` is not a number", k + 2))
                    })
                })
                .collect::<Result<Vec<f64>, _>>()
        })
        .collect::<Result<_, _>>()?;
    Ok((header, rows))
}

/// The index of column `spec` (a header name or a 0-based number).
fn column(spec: &str, header: &[String], path: &Path) -> Result<usize, PhotoError> {
    if let Ok(k) = spec.parse::<usize>() {
        return Ok(k);
    }
    header
        .iter()
        .position(|h| h == spec)
        .ok_or_else(|| read_error(path, format!("no column `{spec}`")))
}

/// Reads the reference of `case` (`None` for `none`).
pub fn read_reference(case: &PhotoCase, root: &Path) -> Result<Option<Reference>, PhotoError> {
    if case.reference_kind == "none" || case.reference.is_empty() {
        return Ok(None);
    }
    let path = root.join(&case.reference);
    let (header, rows) = read_table(&path)?;
    let [x, y, r] =
        [&case.x_col, &case.y_col, &case.r_col].map(|spec| column(spec, &header, &path));
    let (x, y, r) = (x?, y?, r?);
    let named = |name: &str| header.iter().position(|h| h == name);
    let (id, g2) = (named("id"), named("g2"));
    let (fsigma, radius_m) = (named("fsigma"), named("rm_m"));
    let mut fringe_values = Vec::new();
    let mut scales = Vec::new();
    let mut disks = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let at = |c: usize| {
            row.get(c)
                .copied()
                .ok_or_else(|| read_error(&path, format!("line {}: too few columns", k + 2)))
        };
        let optional = |c: Option<usize>| {
            c.and_then(|c| row.get(c).copied())
                .filter(|v| v.is_finite())
        };
        if let (Some(f), Some(m)) = (optional(fsigma), optional(radius_m)) {
            if f > 0.0 && m > 0.0 {
                fringe_values.push(f);
                scales.push(at(r)? / m);
            }
        }
        disks.push(RefDisk {
            x: at(x)?,
            y: at(y)?,
            r: at(r)?,
            id: optional(id).map(|v| v as i64),
            g2: optional(g2),
            force: None,
        });
    }
    let (contacts, two_sided, self_force_rank) = if case.reference_kind == "pegs" {
        let contacts_path = path.with_file_name(
            path.file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .replace("_particles.csv", "_contacts.csv"),
        );
        let pegs = read_pegs_contacts(&contacts_path, &disks)?;
        for (disk, total) in disks.iter_mut().zip(pegs.totals) {
            disk.force = total;
        }
        (Some(pegs.contacts), pegs.two_sided, pegs.self_force_rank)
    } else {
        (None, None, None)
    };
    // One material and one camera per photo: the medians of the disks' values.
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let fringe = (!fringe_values.is_empty()).then(|| (median(fringe_values), median(scales)));
    Ok(Some(Reference {
        disks,
        contacts,
        fringe,
        two_sided,
        self_force_rank,
    }))
}

/// What PeGS's contact list says.
struct PegsContacts {
    /// Contacts between reference disks (indices, smaller first).
    contacts: HashSet<(usize, usize)>,
    /// Each disk's fitted total force ([`RefDisk::force`]).
    totals: Vec<Option<f64>>,
    /// Its own two sides' disagreement ([`Reference::two_sided`]).
    two_sided: Option<f64>,
    /// Its forces ranked against themselves ([`Reference::self_force_rank`]).
    self_force_rank: Option<f64>,
}

/// PeGS's neighbour list (`id, neighbour, …`, a negative neighbour being a wall) as contacts
/// between reference disks, and each disk's fitted total force ([`RefDisk::force`]).
fn read_pegs_contacts(path: &Path, disks: &[RefDisk]) -> Result<PegsContacts, PhotoError> {
    let (header, rows) = read_table(path)?;
    let (a, b) = (
        column("id", &header, path)?,
        column("neighbour", &header, path)?,
    );
    let force = header.iter().position(|h| h == "force_N");
    let by_id: HashMap<i64, usize> = disks
        .iter()
        .enumerate()
        .filter_map(|(k, d)| Some((d.id?, k)))
        .collect();
    let mut totals: Vec<Option<f64>> = vec![None; disks.len()];
    let mut contacts = HashSet::new();
    // |force_N| of each contact as fitted on its first disk.
    let mut sides: HashMap<(usize, usize), f64> = HashMap::new();
    for row in &rows {
        let (Some(&i), Some(&j)) = (row.get(a), row.get(b)) else {
            continue;
        };
        let Some(&k) = by_id.get(&(i as i64)) else {
            continue;
        };
        // A row with empty fields (no fitted force) is shorter than the header: its columns
        // past the gap are not where the header says.
        let fitted = force
            .filter(|_| row.len() == header.len())
            .and_then(|c| row.get(c))
            .filter(|f| f.is_finite());
        if let Some(f) = fitted {
            *totals[k].get_or_insert(0.0) += f.abs();
        }
        if let Some(&l) = by_id.get(&(j as i64)) {
            if k != l {
                contacts.insert((k.min(l), k.max(l)));
                if let Some(f) = fitted {
                    sides.insert((k, l), f.abs());
                }
            }
        }
    }
    let both = sides
        .iter()
        .filter(|((k, l), _)| k < l)
        .filter_map(|(&(k, l), &f)| Some((f, *sides.get(&(l, k))?)));
    let two_sided = median_relative_difference(both);
    // Each disk's (own fits, neighbours' fits) of its contacts fitted from both sides.
    let mut per_disk: HashMap<usize, (f64, f64)> = HashMap::new();
    for (&(k, l), &f) in &sides {
        if let Some(&g) = sides.get(&(l, k)) {
            let sums = per_disk.entry(k).or_default();
            *sums = (sums.0 + f, sums.1 + g);
        }
    }
    let (own, theirs): (Vec<f64>, Vec<f64>) = per_disk.into_values().unzip();
    Ok(PegsContacts {
        two_sided,
        self_force_rank: (own.len() >= 5).then(|| spearman(&own, &theirs)),
        contacts,
        totals,
    })
}

/// How the detection of one photo compares with its reference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhotoScore {
    /// Disks detected.
    pub found: usize,
    /// Reference disks.
    pub reference: usize,
    /// Matched pairs.
    pub matched: usize,
    /// matched / reference.
    pub recall: f64,
    /// matched / found.
    pub precision: f64,
    /// Found disks without a reference disk whose centres lie outside the box of the
    /// reference's centres: where the reference labels nothing (a mask that stops short of the
    /// container's edges), so that whether they are disks it cannot tell.
    pub unlabelled_region: usize,
    /// Centre RMS over the matches after removing their mean offset, pixels.
    pub centre_rms_px: Option<f64>,
    /// Contacts between matched disks: recall against the reference's.
    pub contact_recall: Option<f64>,
    /// And precision.
    pub contact_precision: Option<f64>,
    /// The best that a threshold on the contacts' photoelastic evidence (the smaller of
    /// contacts.csv's `g2_i`, `g2_j`, as `--contact-g2-min` applies it) could give against the
    /// reference: the largest min(recall, precision) over thresholds.
    pub contact_ceiling: Option<f64>,
    /// The same with the evidence on the chromaticity (`g2c_i`, `g2c_j`, colour photos).
    pub contact_ceiling_chroma: Option<f64>,
    /// How well the geometry of each side agrees with the reference's own contacts: the
    /// standard deviation of the gap d − r_i − r_j over the reference's contacts between
    /// matched disks, pixels, in the reference's circles and in ours.
    pub contact_gap_sd_px: Option<[f64; 2]>,
    /// Spearman of our G² with the reference's, over matched disks.
    pub g2_spearman: Option<f64>,
    /// The same with our G² on the green chromaticity (`g2_chroma`, colour photos).
    pub g2_chroma_spearman: Option<f64>,
    /// Spearman of our force with the reference's fitted force.
    pub force_spearman: Option<f64>,
    /// With fitted forces: the median over contacts fitted on both disks of
    /// |fn_i − fn_j| / ((fn_i + fn_j)/2), the two sides' disagreement (Newton's third law).
    pub two_sided: Option<f64>,
    /// The reference's own ([`Reference::two_sided`]).
    pub reference_two_sided: Option<f64>,
}

/// For each reference disk, the detected disk matching it: nearest centre within 0.25 r and
/// radius within 20%, each detected disk used once (closest pairs first).
pub fn match_reference(reference: &[RefDisk], frame: &Frame) -> Vec<Option<usize>> {
    let p = &frame.particles;
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (k, d) in reference.iter().enumerate() {
        for m in 0..p.len() {
            let dist = (p.x[m] - d.x).hypot(p.y[m] - d.y);
            if dist <= 0.25 * d.r && (p.r[m] / d.r - 1.0).abs() <= 0.2 {
                pairs.push((dist, k, m));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut of_ref = vec![None; reference.len()];
    let mut used = vec![false; p.len()];
    for (_, k, m) in pairs {
        if of_ref[k].is_none() && !used[m] {
            of_ref[k] = Some(m);
            used[m] = true;
        }
    }
    of_ref
}

/// Scores `frame` (a detection, in pixels) against `reference`.
pub fn score(reference: &Reference, frame: &Frame) -> PhotoScore {
    let matches = match_reference(&reference.disks, frame);
    let p = &frame.particles;
    let pairs: Vec<(usize, usize)> = matches
        .iter()
        .enumerate()
        .filter_map(|(k, m)| Some((k, (*m)?)))
        .collect();
    let matched = pairs.len();
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let labelled = crate::frame::Domain::around(reference.disks.iter().map(|d| [d.x, d.y, 0.0]));
    let mut is_matched = vec![false; p.len()];
    for &(_, m) in &pairs {
        is_matched[m] = true;
    }
    let unlabelled_region = (0..p.len())
        .filter(|&m| !is_matched[m])
        .filter(|&m| {
            !(labelled.x0..=labelled.x1).contains(&p.x[m])
                || !(labelled.y0..=labelled.y1).contains(&p.y[m])
        })
        .count();
    let centre_rms_px = (matched > 0).then(|| {
        let n = matched as f64;
        let (mx, my) = pairs.iter().fold((0.0, 0.0), |(sx, sy), &(k, m)| {
            let d = &reference.disks[k];
            (sx + (p.x[m] - d.x) / n, sy + (p.y[m] - d.y) / n)
        });
        let sum: f64 = pairs
            .iter()
            .map(|&(k, m)| {
                let d = &reference.disks[k];
                (p.x[m] - d.x - mx).powi(2) + (p.y[m] - d.y - my).powi(2)
            })
            .sum();
        (sum / n).sqrt()
    });
    let (mut contact_recall, mut contact_precision) = (None, None);
    let (mut contact_ceiling, mut contact_ceiling_chroma, mut contact_gap_sd_px) =
        (None, None, None);
    if let Some(true_contacts) = &reference.contacts {
        let to_ref: HashMap<usize, usize> = pairs.iter().map(|&(k, m)| (m, k)).collect();
        let ours: HashSet<(usize, usize)> = frame
            .contacts
            .i
            .iter()
            .zip(&frame.contacts.j)
            .filter_map(|(i, j)| {
                let (a, b) = (*to_ref.get(i)?, *to_ref.get(j)?);
                Some((a.min(b), a.max(b)))
            })
            .collect();
        let between: HashSet<&(usize, usize)> = true_contacts
            .iter()
            .filter(|(a, b)| matches[*a].is_some() && matches[*b].is_some())
            .collect();
        let hits = ours.iter().filter(|c| between.contains(c)).count();
        contact_recall = (!between.is_empty()).then(|| ratio(hits, between.len()));
        contact_precision = (!ours.is_empty()).then(|| ratio(hits, ours.len()));
        contact_ceiling = evidence_ceiling(frame, ["g2_i", "g2_j"], &to_ref, &between);
        contact_ceiling_chroma = evidence_ceiling(frame, ["g2c_i", "g2c_j"], &to_ref, &between);
        let gaps = |of: &dyn Fn(usize) -> [f64; 3]| -> Vec<f64> {
            between
                .iter()
                .map(|&&(a, b)| {
                    let ([xa, ya, ra], [xb, yb, rb]) = (of(a), of(b));
                    (xb - xa).hypot(yb - ya) - ra - rb
                })
                .collect()
        };
        let theirs = gaps(&|k| {
            let d = &reference.disks[k];
            [d.x, d.y, d.r]
        });
        let ours = gaps(&|k| {
            let m = matches[k].expect("between matched disks");
            [p.x[m], p.y[m], p.r[m]]
        });
        use statrs::statistics::Statistics;
        contact_gap_sd_px =
            (between.len() >= 2).then(|| [theirs.population_std_dev(), ours.population_std_dev()]);
    }
    let g2_column = Column::find(&p.extra, "g2");
    let g2_chroma = Column::find(&p.extra, "g2_chroma");
    let rank = |theirs: fn(&RefDisk) -> Option<f64>, ours: &[f64]| {
        let (a, b): (Vec<f64>, Vec<f64>) = pairs
            .iter()
            .filter_map(|&(k, m)| Some((theirs(&reference.disks[k])?, ours[m])))
            .unzip();
        (a.len() >= 5).then(|| spearman(&a, &b))
    };
    PhotoScore {
        found: p.len(),
        reference: reference.disks.len(),
        matched,
        recall: ratio(matched, reference.disks.len()),
        precision: ratio(matched, p.len()),
        unlabelled_region,
        centre_rms_px,
        contact_recall,
        contact_precision,
        contact_ceiling,
        contact_ceiling_chroma,
        contact_gap_sd_px,
        g2_spearman: g2_column.and_then(|c| rank(|d| d.g2, &c.values)),
        g2_chroma_spearman: g2_chroma.and_then(|c| rank(|d| d.g2, &c.values)),
        force_spearman: rank(|d| d.force, &p.force),
        two_sided: two_sided_difference(frame),
        reference_two_sided: reference.two_sided,
    }
}

/// The largest min(recall, precision) against the reference's contacts `between` (matched
/// disks, reference indices) that keeping only our contacts whose smaller face G² (the
/// contacts.csv `columns`, one per disk) reaches a threshold gives, over every threshold;
/// `None` without those columns.
fn evidence_ceiling(
    frame: &Frame,
    columns: [&str; 2],
    to_ref: &HashMap<usize, usize>,
    between: &HashSet<&(usize, usize)>,
) -> Option<f64> {
    let extra = &frame.contacts.extra;
    let (gi, gj) = (
        Column::find(extra, columns[0])?,
        Column::find(extra, columns[1])?,
    );
    // (evidence, whether the reference lists it) of each contact between matched disks.
    let ours: Vec<(f64, bool)> = frame
        .contacts
        .i
        .iter()
        .zip(&frame.contacts.j)
        .zip(gi.values.iter().zip(&gj.values))
        .filter_map(|((i, j), (a, b))| {
            let (x, y) = (*to_ref.get(i)?, *to_ref.get(j)?);
            Some((a.min(*b), between.contains(&(x.min(y), x.max(y)))))
        })
        .collect();
    if ours.is_empty() || between.is_empty() {
        return None;
    }
    Some(best_threshold(ours, between.len()))
}

/// The largest min(recall, precision) that keeping only the contacts whose evidence reaches a
/// threshold gives, over every threshold: `scored` holds each candidate's (evidence, whether
/// the reference lists it), `listed` the number of contacts the reference lists.
pub fn best_threshold(mut scored: Vec<(f64, bool)>, listed: usize) -> f64 {
    // Thresholds at each contact's evidence, strongest first: keeping the k strongest.
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut hits = 0;
    let mut best: f64 = 0.0;
    for (k, (_, is_listed)) in scored.iter().enumerate() {
        hits += usize::from(*is_listed);
        let (recall, precision) = (hits as f64 / listed as f64, hits as f64 / (k + 1) as f64);
        best = best.max(recall.min(precision));
    }
    best
}

/// The median relative difference of the contacts' fn as fitted on either disk (`fn_i`,
/// `fn_j` in contacts.csv) over the contacts where both sides carry load; `None` without them.
pub fn two_sided_difference(frame: &Frame) -> Option<f64> {
    let extra = &frame.contacts.extra;
    let (a, b) = (Column::find(extra, "fn_i")?, Column::find(extra, "fn_j")?);
    median_relative_difference(a.values.iter().copied().zip(b.values.iter().copied()))
}

/// The median over the pairs (a, b) with both > 0 of |a − b| / ((a + b)/2) (`None` for none).
fn median_relative_difference(pairs: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let mut d: Vec<f64> = pairs
        .filter(|(a, b)| *a > 0.0 && *b > 0.0)
        .map(|(a, b)| (a - b).abs() / (0.5 * (a + b)))
        .collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied()
}

/// A series' reference: each frame's disks with their ids, frames in order (PeGS2's
/// `particle_positions.txt`: frame, id, x, y, r, edge per row, no header).
pub fn read_positions(path: &Path) -> Result<Vec<Vec<RefDisk>>, PhotoError> {
    let (_, rows) = read_table(path)?;
    let mut frames: std::collections::BTreeMap<i64, Vec<RefDisk>> = Default::default();
    for (k, row) in rows.iter().enumerate() {
        if row.len() < 5 {
            return Err(read_error(
                path,
                format!(
                    "row {}: {} fields, want frame, id, x, y, r",
                    k + 1,
                    row.len()
                ),
            ));
        }
        frames.entry(row[0] as i64).or_default().push(RefDisk {
            x: row[2],
            y: row[3],
            r: row[4],
            id: Some(row[1] as i64),
            g2: None,
            force: None,
        });
    }
    Ok(frames.into_values().collect())
}

/// How well a series' ids are kept: of the links of the reference (a disk in two consecutive
/// frames), those whose two disks we found with the same `track` id, and of our links between
/// matched disks (one track in two consecutive frames), those that join one reference disk.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackScore {
    /// Reference links.
    pub links: usize,
    /// Reference links kept by our tracks.
    pub kept: usize,
    /// Our links between matched disks.
    pub ours: usize,
    /// Our links that join one reference disk.
    pub right: usize,
}

impl TrackScore {
    /// The share of the reference's links kept.
    pub fn recall(&self) -> f64 {
        self.kept as f64 / self.links.max(1) as f64
    }
    /// The share of our links that are right.
    pub fn precision(&self) -> f64 {
        self.right as f64 / self.ours.max(1) as f64
    }
}

/// Scores the `track` column of the detected `frames` against the reference's frames (in the
/// same order).
pub fn score_tracks(reference: &[Vec<RefDisk>], frames: &[Frame]) -> TrackScore {
    // Per frame: reference id → our track id, for the matched disks.
    let tracks: Vec<HashMap<i64, i64>> = reference
        .iter()
        .zip(frames)
        .map(|(disks, frame)| {
            let Some(track) = Column::find(&frame.particles.extra, "track") else {
                return HashMap::new();
            };
            match_reference(disks, frame)
                .iter()
                .zip(disks)
                .filter_map(|(m, d)| Some((d.id?, track.values[(*m)?] as i64)))
                .collect()
        })
        .collect();
    let mut score = TrackScore::default();
    for (t, pair) in tracks.windows(2).enumerate() {
        let ids = |k: usize| {
            reference[k]
                .iter()
                .filter_map(|d| d.id)
                .collect::<HashSet<_>>()
        };
        let (before, after) = (ids(t), ids(t + 1));
        for id in before.intersection(&after) {
            score.links += 1;
            if let (Some(a), Some(b)) = (pair[0].get(id), pair[1].get(id)) {
                score.kept += usize::from(a == b);
            }
        }
        let by_track: HashMap<i64, i64> = pair[1].iter().map(|(&id, &tr)| (tr, id)).collect();
        for (id, tr) in &pair[0] {
            if let Some(other) = by_track.get(tr) {
                score.ours += 1;
                score.right += usize::from(other == id);
            }
        }
    }
    score
}

/// A floor: the least recall and precision each photo must keep.
pub type Floor = HashMap<String, (f64, f64)>;

/// Reads a floor file (`name,recall,precision`).
pub fn read_floor(path: &Path) -> Result<Floor, PhotoError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| read_error(path, e))?;
    reader
        .deserialize::<(String, f64, f64)>()
        .enumerate()
        .map(|(k, row)| {
            row.map(|(name, r, p)| (name, (r, p)))
                .map_err(|e| read_error(path, format!("row {}: {e}", k + 2)))
        })
        .collect()
}

/// What of the floor `score` falls below (empty: nothing).
pub fn below_floor(name: &str, score: &PhotoScore, floor: &Floor) -> Vec<String> {
    let Some(&(recall, precision)) = floor.get(name) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    // Figures are written with 3 decimals: compare at that precision.
    if score.recall + 5e-4 < recall {
        out.push(format!(
            "{name}: recall {:.3} below the floor {recall:.3}",
            score.recall
        ));
    }
    if score.precision + 5e-4 < precision {
        out.push(format!(
            "{name}: precision {:.3} below the floor {precision:.3}",
            score.precision
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Domain, FrameMeta, Particles, Source, Units};

    fn frame(disks: &[(f64, f64, f64)]) -> Frame {
        let mut p = Particles::default();
        for (k, &(x, y, r)) in disks.iter().enumerate() {
            p.push(k as u64, x, y, r, 1.0);
        }
        let domain = Domain {
            x0: 0.0,
            y0: 0.0,
            x1: 1000.0,
            y1: 1000.0,
        };
        Frame {
            meta: FrameMeta::new(Source::Image, Units::Pixels, domain),
            particles: p,
            contacts: Default::default(),
            walls: None,
        }
    }

    /// A reference of disks (x, y, r) without contacts or material.
    fn reference(disks: &[(f64, f64, f64)]) -> Reference {
        Reference {
            disks: disks
                .iter()
                .map(|&(x, y, r)| RefDisk {
                    x,
                    y,
                    r,
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }

    /// The PeGS reference `<stem>_solved_particles.csv` (with its `_contacts.csv`) in `dir`.
    fn pegs_reference(dir: &Path, stem: &str) -> Reference {
        let case = PhotoCase {
            name: stem.into(),
            image: format!("{stem}.png"),
            reference: format!("{stem}_solved_particles.csv"),
            reference_kind: "pegs".into(),
            x_col: "x_px".into(),
            y_col: "y_px".into(),
            r_col: "r_px".into(),
            args: String::new(),
        };
        read_reference(&case, dir).unwrap().unwrap()
    }

    #[test]
    fn pegs_fitted_forces_are_the_sums_of_its_contact_forces_not_its_f_column() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("a_solved_particles.csv"),
            "id,x_px,y_px,r_px,f,g2\n1,10,10,5,0.5,50\n2,20,10,5,0.1,10\n3,30,10,5,0.2,20\n",
        )
        .unwrap();
        // Disk 3's row has no fitted force: its fields past the gap must not be read as one.
        std::fs::write(
            dir.path().join("a_solved_contacts.csv"),
            "id,neighbour,beta_rad,force_N,alpha_rad,contactG2\n\
             1,2,0,0.25,0.1,7\n1,-1,3.1,-0.5,0,9\n2,1,3.1,0.35,0.1,7\n3,2,3.1,,,4\n",
        )
        .unwrap();
        let reference = pegs_reference(dir.path(), "a");
        let forces: Vec<Option<f64>> = reference.disks.iter().map(|d| d.force).collect();
        assert_eq!(forces, [Some(0.75), Some(0.35), None]);
        // Its own two sides of contact 1–2: 0.25 and 0.35.
        let two_sided = reference.two_sided.unwrap();
        assert!((two_sided - 0.1 / 0.3).abs() < 1e-12, "{two_sided}");
        let contacts = reference.contacts.unwrap();
        assert_eq!(contacts, HashSet::from([(0, 1), (1, 2)]));
    }

    #[test]
    fn pegs_forces_rank_against_themselves_as_its_two_sides_agree() {
        // A chain of six disks, contact k–(k+1) carrying k: fitted alike on both sides, each
        // disk's own sum equals its neighbours' (rank 1); with the neighbours' fits falling as
        // 10/k² the two sums rank apart (−0.66).
        let self_rank = |neighbours_fit: fn(f64) -> f64| {
            let dir = tempfile::tempdir().unwrap();
            let particles: String = (1..=6).map(|k| format!("{k},{},10,5\n", 10 * k)).collect();
            std::fs::write(
                dir.path().join("c_solved_particles.csv"),
                format!("id,x_px,y_px,r_px\n{particles}"),
            )
            .unwrap();
            let mut contacts = String::from("id,neighbour,beta_rad,force_N\n");
            for k in 1..=5 {
                let f = k as f64;
                contacts += &format!(
                    "{k},{},0,{f}\n{},{k},3.1,{}\n",
                    k + 1,
                    k + 1,
                    neighbours_fit(f)
                );
            }
            std::fs::write(dir.path().join("c_solved_contacts.csv"), contacts).unwrap();
            let reference = pegs_reference(dir.path(), "c");
            reference.self_force_rank.unwrap()
        };
        assert!((self_rank(|f| f) - 1.0).abs() < 1e-12);
        assert!(self_rank(|f| 10.0 / (f * f)) < 0.0);
    }

    /// Three disks in two frames: one keeps its track, two swap theirs, and a fourth is missed
    /// in the second frame.
    #[test]
    fn tracks_score_the_links_kept_and_the_links_right() {
        let disk = |id, x| RefDisk {
            x,
            y: 100.0,
            r: 20.0,
            id: Some(id),
            g2: None,
            force: None,
        };
        let reference = vec![
            vec![
                disk(1, 100.0),
                disk(2, 200.0),
                disk(3, 300.0),
                disk(4, 400.0),
            ],
            vec![
                disk(1, 102.0),
                disk(2, 202.0),
                disk(3, 302.0),
                disk(4, 402.0),
            ],
        ];
        let with_tracks = |xs: &[f64], tracks: &[f64]| {
            let mut f = frame(&xs.iter().map(|&x| (x, 100.0, 20.0)).collect::<Vec<_>>());
            f.particles.extra.push(crate::frame::Column {
                name: "track".into(),
                values: tracks.to_vec(),
            });
            f
        };
        let frames = [
            with_tracks(&[100.0, 200.0, 300.0, 400.0], &[0.0, 1.0, 2.0, 3.0]),
            with_tracks(&[102.0, 202.0, 302.0], &[0.0, 2.0, 1.0]),
        ];
        let score = score_tracks(&reference, &frames);
        assert_eq!(
            score,
            TrackScore {
                links: 4,
                kept: 1,
                ours: 3,
                right: 1
            }
        );
        assert!((score.recall() - 0.25).abs() < 1e-12);
    }

    /// A row of four touching disks (radius 40, 80 px apart) whose reference lists the outer
    /// two pairs. Our three contacts carry evidence: the listed pairs 5e-4 and 3e-4 on their
    /// weaker side, the unlisted middle pair 4e-4. Keeping the two strongest gives 1/2 both
    /// ways, keeping all three 1 and 2/3: the best threshold reaches 2/3. The reference's radii
    /// are 1 px short on the first two disks, so its gaps spread where ours do not.
    #[test]
    fn the_evidence_ceiling_is_the_best_threshold_and_gaps_spread_with_the_circles() {
        let reference = Reference {
            contacts: Some([(0, 1), (2, 3)].into_iter().collect()),
            ..reference(&[
                (100.0, 100.0, 39.0),
                (180.0, 100.0, 39.0),
                (260.0, 100.0, 40.0),
                (340.0, 100.0, 40.0),
            ])
        };
        let mut detected = frame(&[
            (100.0, 100.0, 40.0),
            (180.0, 100.0, 40.0),
            (260.0, 100.0, 40.0),
            (340.0, 100.0, 40.0),
        ]);
        for (i, j) in [(0, 1), (1, 2), (2, 3)] {
            detected.contacts.push(i, j, 0.0, 0.0);
        }
        detected.contacts.extra = vec![
            crate::frame::Column {
                name: "g2_i".into(),
                values: vec![5e-4, 4e-4, 9e-4],
            },
            crate::frame::Column {
                name: "g2_j".into(),
                values: vec![8e-4, 6e-4, 3e-4],
            },
        ];
        let s = score(&reference, &detected);
        assert_eq!(s.contact_recall, Some(1.0));
        assert!((s.contact_precision.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.contact_ceiling.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        // Reference gaps +2 and 0 (spread 1), ours 0 and 0.
        let [theirs, ours] = s.contact_gap_sd_px.unwrap();
        assert!((theirs - 1.0).abs() < 1e-12 && ours.abs() < 1e-12);
        // Without the evidence columns there is no ceiling.
        detected.contacts.extra.clear();
        assert_eq!(score(&reference, &detected).contact_ceiling, None);
    }

    #[test]
    fn matching_takes_the_centre_and_radius_rules_and_removes_a_common_offset() {
        let reference = reference(&[
            (100.0, 100.0, 40.0),
            (300.0, 100.0, 40.0),
            (200.0, 200.0, 40.0),
        ]);
        // Shifted by (3, −2): all within 0.25 r; the third's radius is 30% off; one extra disk.
        let detected = frame(&[
            (103.0, 98.0, 41.0),
            (303.0, 98.0, 39.0),
            (203.0, 198.0, 52.0),
            (500.0, 500.0, 40.0),
        ]);
        let s = score(&reference, &detected);
        assert_eq!((s.matched, s.found, s.reference), (2, 4, 3));
        // Of the two unmatched, (500, 500) lies beyond the reference's centres, the third
        // disk (radius off) among them.
        assert_eq!(s.unlabelled_region, 1);
        assert!((s.recall - 2.0 / 3.0).abs() < 1e-12 && (s.precision - 0.5).abs() < 1e-12);
        assert!(
            s.centre_rms_px.unwrap() < 1e-9,
            "a common offset is no error"
        );
        let floor: Floor = [("a".to_string(), (0.6, 0.6))].into_iter().collect();
        assert_eq!(below_floor("a", &s, &floor).len(), 1, "precision 0.5 < 0.6");
        assert!(below_floor("b", &s, &floor).is_empty());
    }
}
