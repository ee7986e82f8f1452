//! `photonet look FRAME --out DIR`: a photo beside the renderer's picture of what
//! `photonet detect --fit-forces` read on it, with the figures that tell the two apart.

use super::output::OutputDir;
use crate::detect::parallax::Parallax;
use crate::frame::Frame;
use crate::picture::{self, Channel};
use crate::stress::inversion::Optics;
use crate::validation::look::{self, Comparison, Figures};
use anyhow::{bail, Context};
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Arguments of `photonet look`.
#[derive(Debug, Args)]
pub struct LookArgs {
    /// A frame folder written by `photonet detect --fit-forces` (its frame.json names the photo,
    /// the stress channel and the optics measured on it).
    #[arg(value_name = "FRAME")]
    pub frame: PathBuf,
    /// The photo, when it is no longer where frame.json's `image` says.
    #[arg(long)]
    pub photo: Option<PathBuf>,
    /// Output folder: look.png (the photo, left, beside its rendering), rendering.png (the
    /// rendering alone, on the photo's pixels), textured.png (the rendering with the texture
    /// that gives it the photo's G² in the quietest disks) and look.json (the figures and the
    /// camera).
    #[arg(long, default_value = "look")]
    pub out: PathBuf,
    /// The part of the pictures look.png shows, pixels: x0,y0,x1,y1 (default: all of them).
    #[arg(long, value_delimiter = ',', value_name = "X0,Y0,X1,Y1")]
    pub crop: Option<Vec<u32>>,
}

/// What frame.json says about the picture the frame was read from.
struct Detected {
    photo: PathBuf,
    stress_channel: Channel,
    optics: Optics,
    margin_px: f64,
    parallax: Option<Parallax>,
}

/// Reads the photo's path, stress channel, fitted optics and G² margin from the frame's
/// frame.json; the errors name the frame and say what to do.
fn detected(frame: &Frame, dir: &Path) -> anyhow::Result<Detected> {
    let extra = &frame.meta.extra;
    let Some(optics) = extra.get("fit_optics") else {
        bail!(
            "{}: its forces were not fitted: run `photonet detect --fit-forces` first",
            dir.display()
        );
    };
    let optics: Optics = serde_json::from_value(optics.clone())
        .with_context(|| format!("{}: frame.json's fit_optics", dir.display()))?;
    let stress_channel = match extra.get("detection").and_then(|d| d.get("stress_channel")) {
        Some(c) => serde_json::from_value(c.clone())
            .with_context(|| format!("{}: frame.json's stress_channel", dir.display()))?,
        None => Channel::Gray,
    };
    let parallax = match extra.get("detection").and_then(|d| d.get("parallax")) {
        Some(p) => serde_json::from_value(p.clone())
            .with_context(|| format!("{}: frame.json's parallax", dir.display()))?,
        None => None,
    };
    let Some(margin_px) = extra.get("g2_margin_px").and_then(Value::as_f64) else {
        bail!("{}: frame.json has no g2_margin_px", dir.display());
    };
    let Some(photo) = extra.get("image").and_then(Value::as_str) else {
        bail!("{}: frame.json names no image: give --photo", dir.display());
    };
    Ok(Detected {
        photo: PathBuf::from(photo),
        stress_channel,
        optics,
        margin_px,
        parallax,
    })
}

/// Checks a crop against the photo's size.
fn crop(given: &Option<Vec<u32>>, (width, height): (u32, u32)) -> anyhow::Result<Option<[u32; 4]>> {
    let Some(v) = given else {
        return Ok(None);
    };
    let &[x0, y0, x1, y1] = v.as_slice() else {
        bail!("--crop: expected x0,y0,x1,y1, got {v:?}");
    };
    if !(x0 < x1 && y0 < y1 && x1 <= width && y1 <= height) {
        bail!("--crop {v:?}: needs x0 < x1 ≤ {width} and y0 < y1 ≤ {height} (the photo's size)");
    }
    Ok(Some([x0, y0, x1, y1]))
}

/// Runs `photonet look`.
pub fn run(args: &LookArgs) -> anyhow::Result<()> {
    let frame = Frame::read(&args.frame)?;
    let mut detected = detected(&frame, &args.frame)?;
    if let Some(p) = &args.photo {
        detected.photo = p.clone();
    } else if !detected.photo.is_file() {
        bail!(
            "{}: frame.json's image {} is not there: give --photo",
            args.frame.display(),
            detected.photo.display()
        );
    }
    let photo = picture::read(&detected.photo)?;
    let crop = crop(&args.crop, (photo.width(), photo.height()))?;
    let drawn = look::look(
        &photo,
        &frame,
        detected.stress_channel,
        detected.optics,
        detected.margin_px,
        detected.parallax,
    )
    .with_context(|| format!("{} on {}", args.frame.display(), detected.photo.display()))?;

    let out = OutputDir::new(
        &args.out,
        &[args.frame.clone(), detected.photo.clone()],
        "look",
    )?;
    let save = |name: &str, picture: image::DynamicImage| -> anyhow::Result<()> {
        let path = out.path().join(name);
        picture
            .save(&path)
            .with_context(|| format!("cannot write {}", path.display()))
    };
    let stress;
    let shown = match drawn.camera.white_light {
        Some(_) => &photo,
        None => {
            stress = image::DynamicImage::ImageLuma8(
                picture::channel(&photo, detected.stress_channel).to_luma8(),
            );
            &stress
        }
    };
    save(
        "look.png",
        look::side_by_side(shown, &drawn.picture, crop).into(),
    )?;
    save("rendering.png", drawn.picture)?;
    save("textured.png", drawn.textured)?;
    let record = json!({
        "frame": args.frame.display().to_string(),
        "photo": detected.photo.display().to_string(),
        "stress_channel": detected.stress_channel,
        "comparison": drawn.comparison,
        "camera": drawn.camera,
    });
    let path = out.path().join("look.json");
    std::fs::write(&path, serde_json::to_string_pretty(&record)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    let written = out.commit()?;
    print!("{}", table(&detected.photo, &drawn.comparison));
    println!("wrote {}", written.display());
    Ok(())
}

/// One figure read off one picture's figures.
type Reading = fn(&Figures) -> f64;

/// The comparison as a small table.
fn table(photo: &Path, c: &Comparison) -> String {
    let mut s = format!(
        "{}: {} disks whole in the photo, the quietest {} for the texture\n",
        photo.display(),
        c.disks,
        c.quiet_disks
    );
    s += &format!(
        "{:<28} {:>10} {:>10} {:>10}\n",
        "", "photo", "rendering", "textured"
    );
    let sides = [&c.photo, &c.rendering, &c.textured];
    let rows: [(&str, Reading); 6] = [
        ("level between disks", |f| f.background),
        ("level in quiet disks", |f| f.quiet_level),
        ("G² of quiet disks (×1e-4)", |f| 1e4 * f.quiet_g2),
        ("rim band of G², px", |f| f.rim_band_px),
        ("outline: level at the rim", |f| f.outline_level),
        ("outline: width, px", |f| f.outline_px),
    ];
    for (name, value) in rows {
        s += &format!(
            "{name:<28} {:>10.3} {:>10.3} {:>10.3}\n",
            value(sides[0]),
            value(sides[1]),
            value(sides[2])
        );
    }
    s += &format!(
        "disks' G², Spearman photo–rendering {:.3}, textured–rendering {:.3} (texture a = {:.3} \
         over ℓ = {:.2} px); RMS level difference inside the disks {:.3}\n",
        c.g2_spearman, c.textured_g2_spearman, c.texture, c.texture_px, c.rms_inside
    );
    s
}
