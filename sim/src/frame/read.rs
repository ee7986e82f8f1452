//! Reading and validating a frame directory.

use super::table::{Row, Table};
use super::{
    files, Column, Contacts, Domain, Frame, FrameError, FrameMeta, Particles, Wall, WallContacts,
    FORMAT,
};
use std::collections::{HashMap, HashSet};
use std::path::Path;

const PARTICLE_COLUMNS: [&str; 5] = ["id", "x", "y", "r", "force"];
const CONTACT_COLUMNS: [&str; 4] = ["i", "j", "fn", "ft"];
const WALL_COLUMNS: [&str; 4] = ["i", "wall", "fn", "ft"];

impl Frame {
    /// Reads and validates the frame in directory `dir`.
    ///
    /// ```
    /// # use photonet_sim::frame::Frame;
    /// let err = Frame::read(std::path::Path::new("/no/such/frame")).unwrap_err();
    /// assert!(err.to_string().starts_with("/no/such/frame/frame.json"));
    /// ```
    pub fn read(dir: &Path) -> Result<Frame, FrameError> {
        let meta = read_meta(&dir.join(files::META))?;
        let particles_path = dir.join(files::PARTICLES);
        let particles = read_particles(&particles_path, &meta.domain)?;
        let index: HashMap<u64, usize> = particles
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        let contacts = read_contacts(&dir.join(files::CONTACTS), &index)?;
        let walls_path = dir.join(files::WALLS);
        let walls = if walls_path.exists() {
            Some(read_walls(&walls_path, &index)?)
        } else {
            None
        };
        Ok(Frame {
            meta,
            particles,
            contacts,
            walls,
        })
    }
}

fn read_meta(path: &Path) -> Result<FrameMeta, FrameError> {
    let text = std::fs::read_to_string(path).map_err(|source| FrameError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let invalid = |message: String| FrameError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    // A byte-order mark, as some editors write, is not part of the JSON.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    if text.trim().is_empty() {
        return Err(invalid(
            "empty file: expected the frame's metadata as JSON".to_string(),
        ));
    }
    let meta: FrameMeta = serde_json::from_str(text).map_err(|source| FrameError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    if meta.format != FORMAT {
        return Err(invalid(format!(
            "format is `{}`, this version reads `{FORMAT}`",
            meta.format
        )));
    }
    let d = meta.domain;
    if ![d.x0, d.y0, d.x1, d.y1].iter().all(|v| v.is_finite()) || d.x1 <= d.x0 || d.y1 <= d.y0 {
        return Err(invalid(format!(
            "domain {{x0: {}, y0: {}, x1: {}, y1: {}}} must be finite with x1 > x0 and y1 > y0",
            d.x0, d.y0, d.x1, d.y1
        )));
    }
    if let Some(rho) = meta.rho {
        if !(rho > 0.0 && rho <= 1.0) {
            return Err(invalid(format!(
                "rho is {rho}: a packing fraction lies in (0, 1]"
            )));
        }
    }
    if let Some(l) = meta.system.get("L") {
        if !l.as_f64().is_some_and(|v| v > 0.0 && v.is_finite()) {
            return Err(invalid(format!(
                "system.L is {l}: the wall length must be a positive number"
            )));
        }
    }
    Ok(meta)
}

/// The optional columns of a table: those not in `required`, with their indices.
fn optional_columns(table: &Table, required: &[&str]) -> Vec<(usize, Column)> {
    table
        .headers()
        .iter()
        .enumerate()
        .filter(|(_, h)| !required.contains(&h.as_str()))
        .map(|(k, h)| {
            (
                k,
                Column {
                    name: h.clone(),
                    values: Vec::new(),
                },
            )
        })
        .collect()
}

fn push_optional(row: &Row, columns: &mut [(usize, Column)]) -> Result<(), FrameError> {
    for (k, column) in columns.iter_mut() {
        column.values.push(row.finite(*k)?);
    }
    Ok(())
}

/// Reads `particles.csv`; every centre must lie in `domain` and every radius be at most half the
/// domain's shorter side, both up to a rounding error (a domain drawn around one disk is exactly
/// its diameter wide).
fn read_particles(path: &Path, domain: &Domain) -> Result<Particles, FrameError> {
    let slack = 1e-9 * domain.width().max(domain.height());
    let r_max = 0.5 * domain.width().min(domain.height());
    let table = Table::open(path, &PARTICLE_COLUMNS)?;
    let cols = table.required();
    let mut optional = optional_columns(&table, &PARTICLE_COLUMNS);
    let mut p = Particles::default();
    let mut seen = HashSet::new();
    table.for_each_row(|row| {
        let id = row.id(cols[0])?;
        if !seen.insert(id) {
            return Err(row.error(cols[0], format!("duplicate particle id {id}")));
        }
        let r = row.finite(cols[3])?;
        if r <= 0.0 {
            return Err(row.error(cols[3], format!("radius {r} is not positive")));
        }
        if r > r_max + slack {
            return Err(row.error(
                cols[3],
                format!("radius {r} is more than half the domain's shorter side ({r_max})"),
            ));
        }
        let (x, y) = (row.finite(cols[1])?, row.finite(cols[2])?);
        let d = domain;
        for (col, v, lo, hi) in [(cols[1], x, d.x0, d.x1), (cols[2], y, d.y0, d.y1)] {
            if v < lo - slack || v > hi + slack {
                return Err(row.error(
                    col,
                    format!(
                        "particle {id} at ({x}, {y}) lies outside the domain [{}, {}] × [{}, {}] of frame.json",
                        d.x0, d.x1, d.y0, d.y1
                    ),
                ));
            }
        }
        p.push(id, x, y, r, row.non_negative(cols[4])?);
        push_optional(row, &mut optional)
    })?;
    if p.is_empty() {
        return Err(FrameError::Invalid {
            path: path.to_path_buf(),
            message: "no particles: the file has a header but no rows".to_string(),
        });
    }
    p.extra = optional.into_iter().map(|(_, c)| c).collect();
    Ok(p)
}

/// Looks up particle id in column `col` of `row`.
fn particle_index(row: &Row, col: usize, index: &HashMap<u64, usize>) -> Result<usize, FrameError> {
    let id = row.id(col)?;
    index.get(&id).copied().ok_or_else(|| {
        row.error(
            col,
            format!("unknown particle id {id} (not in particles.csv)"),
        )
    })
}

fn read_contacts(path: &Path, index: &HashMap<u64, usize>) -> Result<Contacts, FrameError> {
    let table = Table::open(path, &CONTACT_COLUMNS)?;
    let cols = table.required();
    let mut optional = optional_columns(&table, &CONTACT_COLUMNS);
    let mut c = Contacts::default();
    let mut seen = HashSet::new();
    table.for_each_row(|row| {
        let i = particle_index(row, cols[0], index)?;
        let j = particle_index(row, cols[1], index)?;
        let (id_i, id_j) = (row.id(cols[0])?, row.id(cols[1])?);
        if id_i >= id_j {
            return Err(row.error(
                cols[1],
                format!("contact {id_i},{id_j}: the format requires i < j"),
            ));
        }
        if !seen.insert((id_i, id_j)) {
            return Err(row.error(cols[1], format!("duplicate contact {id_i},{id_j}")));
        }
        c.push(i, j, row.non_negative(cols[2])?, row.finite(cols[3])?);
        push_optional(row, &mut optional)
    })?;
    c.extra = optional.into_iter().map(|(_, c)| c).collect();
    Ok(c)
}

fn read_walls(path: &Path, index: &HashMap<u64, usize>) -> Result<WallContacts, FrameError> {
    let table = Table::open(path, &WALL_COLUMNS)?;
    let cols = table.required();
    let mut optional = optional_columns(&table, &WALL_COLUMNS);
    let mut w = WallContacts::default();
    table.for_each_row(|row| {
        w.particle.push(particle_index(row, cols[0], index)?);
        let name = row.text(cols[1]);
        w.wall.push(Wall::from_name(name).ok_or_else(|| {
            row.error(
                cols[1],
                format!("`{name}` is not one of left, right, bottom, top"),
            )
        })?);
        w.normal.push(row.non_negative(cols[2])?);
        w.tangential.push(row.finite(cols[3])?);
        push_optional(row, &mut optional)
    })?;
    w.extra = optional.into_iter().map(|(_, c)| c).collect();
    Ok(w)
}
