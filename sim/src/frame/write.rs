//! Writing a frame directory atomically.

use super::{files, Column, Frame, FrameError};
use crate::output::StagedDir;
use std::io::Write;
use std::path::Path;

impl Frame {
    /// Writes the frame to directory `dir`, replacing any frame there (a folder that holds
    /// files but no `frame.json` is refused).
    ///
    /// The files are written to a temporary directory beside `dir` that is swapped into place
    /// when all of them are complete ([`crate::output::StagedDir`]), so a reader never sees half
    /// a frame.
    pub fn write(&self, dir: &Path) -> Result<(), FrameError> {
        let stage = StagedDir::new(dir, &[files::META])?;
        self.write_files(stage.path())?;
        stage.commit()?;
        Ok(())
    }

    /// Writes the frame's files into the existing folder `dir` (one the caller stages and
    /// puts in place itself, as [`Frame::write`] does).
    pub fn write_files(&self, dir: &Path) -> Result<(), FrameError> {
        let meta_path = dir.join(files::META);
        let json = serde_json::to_string_pretty(&self.meta).map_err(|source| FrameError::Json {
            path: meta_path.clone(),
            source,
        })?;
        std::fs::write(&meta_path, json + "\n").map_err(|source| FrameError::Io {
            path: meta_path,
            source,
        })?;

        let p = &self.particles;
        write_csv(
            &dir.join(files::PARTICLES),
            "id,x,y,r,force",
            &p.extra,
            p.len(),
            |k, out| {
                write!(
                    out,
                    "{},{},{},{},{}",
                    p.id[k], p.x[k], p.y[k], p.r[k], p.force[k]
                )
            },
        )?;

        let c = &self.contacts;
        write_csv(
            &dir.join(files::CONTACTS),
            "i,j,fn,ft",
            &c.extra,
            c.len(),
            |k, out| {
                write!(
                    out,
                    "{},{},{},{}",
                    p.id[c.i[k]], p.id[c.j[k]], c.normal[k], c.tangential[k]
                )
            },
        )?;

        if let Some(w) = &self.walls {
            write_csv(
                &dir.join(files::WALLS),
                "i,wall,fn,ft",
                &w.extra,
                w.particle.len(),
                |k, out| {
                    write!(
                        out,
                        "{},{},{},{}",
                        p.id[w.particle[k]],
                        w.wall[k].name(),
                        w.normal[k],
                        w.tangential[k]
                    )
                },
            )?;
        }
        Ok(())
    }
}

/// Writes a CSV with the fixed `header`, then the optional `extra` columns, one row per index.
fn write_csv(
    path: &Path,
    header: &str,
    extra: &[Column],
    rows: usize,
    mut fixed: impl FnMut(usize, &mut dyn Write) -> std::io::Result<()>,
) -> Result<(), FrameError> {
    let mut run = || -> std::io::Result<()> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
        write!(out, "{header}")?;
        for column in extra {
            write!(out, ",{}", column.name)?;
        }
        writeln!(out)?;
        for k in 0..rows {
            fixed(k, &mut out)?;
            for column in extra {
                write!(out, ",{}", column.values[k])?;
            }
            writeln!(out)?;
        }
        out.flush()
    };
    run().map_err(|source| FrameError::Io {
        path: path.to_path_buf(),
        source,
    })
}
