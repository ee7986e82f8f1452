//! The `photonet` command line: raw clap structs here, one file per subcommand, each turning its
//! arguments into checked library parameters before any work starts.

mod analyze;
mod bench;
mod bench_detect;
mod bench_photos;
mod bench_variants;
mod calibrate;
mod demo;
mod detect;
mod discover;
mod look;
mod mission;
mod output;
mod progress;
mod render;
mod simulate;
mod study;
mod validate;
mod values;

use clap::{Parser, Subcommand};

/// Force networks of photoelastic granular packings: analysis of frames (from images or the
/// simulator) after Kovalcinova, Goullet & Kondic.
#[derive(Debug, Parser)]
#[command(name = "photonet", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Cluster statistics over force thresholds: S(F̄), f_p, φ, f_c, ν, D_f, τ, g(r), Q₆.
    Analyze(analyze::AnalyzeArgs),
    /// The paper's DEM compression: ensembles of frames at target packing fractions.
    Simulate(simulate::SimulateArgs),
    /// Synthetic photoelastic (polarized) and bright-field images of frames, with ground truth.
    Render(render::RenderArgs),
    /// Disks, G² and contacts of photoelastic pictures: a frame per picture, with an overlay.
    Detect(detect::DetectArgs),
    /// G² against the known forces of rendered images: linear range, saturation, calibration file.
    Calibrate(calibrate::CalibrateArgs),
    /// A photo beside the renderer's picture of what `detect --fit-forces` read on it, with
    /// figures of both: what the renderer lacks of the real photo.
    Look(look::LookArgs),
    /// The image pipeline against rendered packings with known truth: detection, G², contacts.
    Validate(validate::ValidateArgs),
    /// The mission on a built-in default: simulate, photograph, read the pictures back and
    /// analyse both routes (--lattice: generated packings with a known answer).
    Demo(demo::DemoArgs),
    /// The paper reproduced: the four systems at the paper's packing fractions, simulated,
    /// analysed by size and cut into parts, tabulated (Tables I–II) and drawn.
    Study(study::StudyArgs),
    /// Benchmarks that print figures, against the peers in shared/bench.
    Bench(bench::BenchArgs),
}

/// An error and its causes as one sentence: `a: b: c`, leaving out a cause whose text an
/// earlier part already says (an I/O error that its context quotes) and a context that the next
/// cause repeats at its start (`L = 0` before `L = 0: must be at least 4`).
pub fn error_text(error: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if parts.iter().any(|p| p.contains(&text)) {
            continue;
        }
        match parts.last_mut() {
            Some(last) if text.starts_with(last.as_str()) => *last = text,
            _ => parts.push(text),
        }
    }
    parts.join(": ")
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Analyze(args) => analyze::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Detect(args) => detect::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Look(args) => look::run(&args),
        Command::Validate(args) => validate::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Study(args) => study::run(&args),
        Command::Bench(args) => bench::run(&args),
    }
}
