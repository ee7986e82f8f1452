//! The frame: one packing, as a directory of small files (a contract other tools rely on).
//!
//! A frame is one simulator snapshot or one analysed image:
//!
//! | file | header | meaning |
//! |---|---|---|
//! | `frame.json` | — | `format`, `source`, `units`, `domain`, `rho`, `system`, `seed`, `realization`; unknown keys are kept |
//! | `particles.csv` | `id,x,y,r,force` + optional columns | `force` is the scalar the analysis thresholds |
//! | `contacts.csv` | `i,j,fn,ft` + optional columns | particle–particle contacts only, `i < j` |
//! | `walls.csv` (optional) | `i,wall,fn,ft` | `wall` one of `left,right,bottom,top` |
//!
//! `domain` is the box whose opposite sides a percolating cluster must connect. Lengths are in
//! mean particle diameters (`units = "d"`) or pixels (`units = "px"`). Every reader checks the
//! header, the types, finiteness, the ids and the geometry (each disk centre inside the domain,
//! each radius at most half the domain's shorter side, ρ in (0, 1], `system.L` a positive
//! number), and names the file, line and column of the first problem ([`FrameError`]); CRLF
//! line ends and a UTF-8 byte-order mark are accepted. Writers write a whole frame or nothing:
//! files go to a temporary directory beside the target, which is swapped into place at the end
//! ([`crate::output`]).

mod read;
mod table;
mod write;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::PathBuf;

/// The value of `format` in every `frame.json` this version reads and writes.
pub const FORMAT: &str = "photonet-frame/1";

/// Names of the files of a frame directory.
pub mod files {
    /// Metadata.
    pub const META: &str = "frame.json";
    /// One row per particle.
    pub const PARTICLES: &str = "particles.csv";
    /// One row per particle–particle contact.
    pub const CONTACTS: &str = "contacts.csv";
    /// One row per particle–wall contact (simulator frames).
    pub const WALLS: &str = "walls.csv";
}

/// Where a frame came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// A simulator snapshot: forces are exact.
    Sim,
    /// An analysed photograph: forces are G²-based estimates, or fitted to the fringe patterns.
    Image,
}

/// Length unit of every coordinate and radius in the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Units {
    /// Mean particle diameters, d_ave (simulator frames).
    #[serde(rename = "d")]
    Diameters,
    /// Image pixels (image frames).
    #[serde(rename = "px")]
    Pixels,
}

/// The axis-aligned box `[x0, x1] × [y0, y1]` whose opposite sides a percolating cluster connects.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Left side, in the frame's length unit.
    pub x0: f64,
    /// Bottom side.
    pub y0: f64,
    /// Right side.
    pub x1: f64,
    /// Top side.
    pub y1: f64,
}

impl Domain {
    /// Width `x1 − x0`.
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    /// Height `y1 − y0`.
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
    /// Area `width × height`.
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }
    /// The smallest box holding every disk (x, y, r) whole (an inverted box for none).
    pub fn around(disks: impl Iterator<Item = [f64; 3]>) -> Domain {
        disks.fold(
            Domain {
                x0: f64::INFINITY,
                y0: f64::INFINITY,
                x1: f64::NEG_INFINITY,
                y1: f64::NEG_INFINITY,
            },
            |d, [x, y, r]| Domain {
                x0: d.x0.min(x - r),
                y0: d.y0.min(y - r),
                x1: d.x1.max(x + r),
                y1: d.y1.max(y + r),
            },
        )
    }
    /// Whether the point lies in `[x0, x1) × [y0, y1)`.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// The contents of `frame.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameMeta {
    /// Always [`FORMAT`].
    pub format: String,
    /// Simulator or image.
    pub source: Source,
    /// Length unit.
    pub units: Units,
    /// The percolation box.
    pub domain: Domain,
    /// Packing fraction: particle area over the domain's area (absent for images that do not know it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
    /// System parameters, for example `L` (wall length in diameters), `rp`, `mu`.
    #[serde(default)]
    pub system: Map<String, Value>,
    /// Seed of the random generator that made the frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Index of the realization within its ensemble.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realization: Option<u64>,
    /// Every other key, kept as read and written back unchanged.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

impl FrameMeta {
    /// Metadata with the required keys and nothing else.
    pub fn new(source: Source, units: Units, domain: Domain) -> Self {
        FrameMeta {
            format: FORMAT.to_string(),
            source,
            units,
            domain,
            rho: None,
            system: Map::new(),
            seed: None,
            realization: None,
            extra: Map::new(),
        }
    }

    /// `system.L`, the wall length in diameters, when the frame states it.
    pub fn system_size(&self) -> Option<f64> {
        self.system.get("L").and_then(Value::as_f64)
    }
}

/// An optional numeric column of a CSV file, kept so that a frame round-trips.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Header name.
    pub name: String,
    /// One value per row.
    pub values: Vec<f64>,
}

impl Column {
    /// The column named `name` among `extra` (a table's optional columns).
    pub fn find<'a>(extra: &'a [Column], name: &str) -> Option<&'a Column> {
        extra.iter().find(|c| c.name == name)
    }
}

/// The particles of a frame, as a structure of arrays (row `k` of `particles.csv` is index `k`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Particle ids as written in the file (unique, not necessarily contiguous).
    pub id: Vec<u64>,
    /// Centre x, in the frame's length unit.
    pub x: Vec<f64>,
    /// Centre y.
    pub y: Vec<f64>,
    /// Radius.
    pub r: Vec<f64>,
    /// The thresholded scalar: total normal force (simulator, or fitted on images) or the
    /// G²-based measure (images), ≥ 0.
    pub force: Vec<f64>,
    /// Optional columns (`g2`, `fx`, `fy`, `torque`, …).
    pub extra: Vec<Column>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
    /// The smallest box holding every disk whole: min(x − r) … max(x + r), likewise in y
    /// (empty particles give an inverted box).
    pub fn bounding_box(&self) -> Domain {
        Domain::around((0..self.len()).map(|k| [self.x[k], self.y[k], self.r[k]]))
    }

    /// Appends one particle with no optional columns.
    pub fn push(&mut self, id: u64, x: f64, y: f64, r: f64, force: f64) {
        self.id.push(id);
        self.x.push(x);
        self.y.push(y);
        self.r.push(r);
        self.force.push(force);
    }
}

/// Particle–particle contacts, as a structure of arrays of particle indices (not ids).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contacts {
    /// Index of the first particle (the one with the smaller id).
    pub i: Vec<usize>,
    /// Index of the second particle.
    pub j: Vec<usize>,
    /// Normal force magnitude, ≥ 0.
    pub normal: Vec<f64>,
    /// Tangential force (signed).
    pub tangential: Vec<f64>,
    /// Optional columns (`cx`, `cy`, …).
    pub extra: Vec<Column>,
}

impl Contacts {
    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.i.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }
    /// Appends one contact between particle indices `i` and `j`.
    pub fn push(&mut self, i: usize, j: usize, normal: f64, tangential: f64) {
        self.i.push(i);
        self.j.push(j);
        self.normal.push(normal);
        self.tangential.push(tangential);
    }
}

/// One of the four sides of the box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wall {
    /// x = x0.
    Left,
    /// x = x1.
    Right,
    /// y = y0.
    Bottom,
    /// y = y1.
    Top,
}

impl Wall {
    /// The name used in `walls.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Wall::Left => "left",
            Wall::Right => "right",
            Wall::Bottom => "bottom",
            Wall::Top => "top",
        }
    }
    /// Parses a name used in `walls.csv`.
    pub fn from_name(name: &str) -> Option<Wall> {
        match name {
            "left" => Some(Wall::Left),
            "right" => Some(Wall::Right),
            "bottom" => Some(Wall::Bottom),
            "top" => Some(Wall::Top),
            _ => None,
        }
    }
}

/// Particle–wall contacts (`walls.csv`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallContacts {
    /// Index of the particle.
    pub particle: Vec<usize>,
    /// Which wall.
    pub wall: Vec<Wall>,
    /// Normal force magnitude, ≥ 0.
    pub normal: Vec<f64>,
    /// Tangential force (signed).
    pub tangential: Vec<f64>,
    /// Optional columns, in file order (the simulator's contact point `cx`, `cy` on the disk's
    /// rim: its walls are rows of disks, so a contact need not face the wall squarely).
    pub extra: Vec<Column>,
}

/// One packing: metadata, particles, contacts and (for simulator frames) wall contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// `frame.json`.
    pub meta: FrameMeta,
    /// `particles.csv`.
    pub particles: Particles,
    /// `contacts.csv`.
    pub contacts: Contacts,
    /// `walls.csv`, when present.
    pub walls: Option<WallContacts>,
}

impl Frame {
    /// Mean particle diameter, in the frame's length unit (0 for an empty frame).
    pub fn mean_diameter(&self) -> f64 {
        let n = self.particles.len();
        if n == 0 {
            return 0.0;
        }
        2.0 * self.particles.r.iter().sum::<f64>() / n as f64
    }
}

/// Why a frame could not be read or written. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// `frame.json` is not valid JSON or lacks a required key.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error, with line and column.
        source: serde_json::Error,
    },
    /// A CSV file has a bad header or a bad value.
    #[error("{path}: line {line}{}: {message}", column.as_ref().map(|c| format!(", column `{c}`")).unwrap_or_default())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column, when one is at fault.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// The frame's folder could not be put in place.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// The file parses but breaks a rule of the format (an empty frame, a bad domain, …).
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}
