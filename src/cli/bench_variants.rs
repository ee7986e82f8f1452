//! `photonet bench variants DIR --out OUT`: each photo of `DIR/cases.csv` that has a reference,
//! rotated, halved, vignetted and softened ([`crate::bench::variants`]), written to OUT with its
//! moved reference and a `cases.csv` that `photonet bench photos OUT` scores.

use crate::bench::photos;
use crate::bench::variants::Variant;
use anyhow::{bail, Context};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `photonet bench variants`.
#[derive(Debug, Args)]
pub struct VariantsBench {
    /// Folder holding cases.csv and the photos it names (read only).
    pub dir: PathBuf,
    /// New folder for the variants, their references and their cases.csv (refused if it exists).
    #[arg(long)]
    pub out: PathBuf,
}

/// Writes the variants.
pub fn run(args: &VariantsBench) -> anyhow::Result<()> {
    let cases = photos::read_cases(&args.dir.join("cases.csv"))?;
    if args.out.exists() {
        bail!("{}: exists; give a new folder", args.out.display());
    }
    // Everything is written to a sibling scratch folder first and moved into place at the end:
    // a photo that fails leaves no half-written OUT.
    let parent = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    std::fs::create_dir_all(parent).with_context(|| parent.display().to_string())?;
    let scratch = tempfile::tempdir_in(parent).context("cannot create a scratch folder")?;
    let mut table = csv::Writer::from_path(scratch.path().join("cases.csv"))?;
    table.write_record([
        "name",
        "image",
        "reference",
        "reference_kind",
        "x_col",
        "y_col",
        "r_col",
        "args",
    ])?;
    for case in &cases {
        let Some(reference) = photos::read_reference(case, &args.dir)? else {
            continue;
        };
        let path = args.dir.join(&case.image);
        let photo = crate::picture::read(&path).with_context(|| format!("case {}", case.name))?;
        for variant in Variant::ALL {
            let name = format!("{}_{}", case.name, variant.name());
            let (changed, disks) = variant.apply(&photo, &reference.disks);
            let image = format!("{name}.{}", variant.extension());
            variant
                .write(&changed, &scratch.path().join(&image))
                .with_context(|| format!("{name}: cannot write {image}"))?;
            let reference = format!("{name}_ref.csv");
            let mut file = std::fs::File::create(scratch.path().join(&reference))
                .with_context(|| format!("{name}: cannot write {reference}"))?;
            writeln!(file, "x,y,r")?;
            for d in &disks {
                writeln!(file, "{},{},{}", d.x, d.y, d.r)?;
            }
            table.write_record([
                name.as_str(),
                &image,
                &reference,
                "centres",
                "x",
                "y",
                "r",
                &scaled_sizes(&case.args, variant.scale()),
            ])?;
            println!("{name}: {} reference disks", disks.len());
        }
    }
    table.flush()?;
    let kept = scratch.keep();
    if let Err(e) = std::fs::rename(&kept, &args.out) {
        // The scratch folder is our own: nothing of the user's is in it.
        let _ = std::fs::remove_dir_all(&kept);
        bail!("cannot move the variants to {}: {e}", args.out.display());
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

/// The case's arguments with its sizes (`--radius MIN:MAX`, `--diameter-px D`) multiplied by
/// `scale`, for a variant that changes the photo's scale.
fn scaled_sizes(args: &str, scale: f64) -> String {
    let mut out = Vec::new();
    let mut words = args.split_whitespace();
    while let Some(w) = words.next() {
        out.push(w.to_string());
        let value = match w {
            "--radius" | "--diameter-px" => words.next(),
            _ => None,
        };
        if let Some(v) = value {
            let scaled: Vec<String> = v
                .split(':')
                .map(|x| {
                    x.parse::<f64>()
                        .map_or(x.to_string(), |x| format!("{}", x * scale))
                })
                .collect();
            out.push(scaled.join(":"));
        }
    }
    out.join(" ")
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_variants_sizes_follow_its_scale() {
        assert_eq!(
            super::scaled_sizes("--channel red --radius 45:56 --diameter-px 30", 0.5),
            "--channel red --radius 22.5:28 --diameter-px 15"
        );
    }
}
