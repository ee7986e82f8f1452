//! Command-line spellings of the library's enums: clap stays at the edge, the library types
//! carry no clap derive.

use crate::analysis::network::SpanRule;
use crate::detect::PictureKind;
use crate::picture::Channel;
use crate::synthetic::ForceModel;
use crate::validation::Pictures;
use clap::builder::PossibleValue;
use photonet_sim::render::optics::Polariscope;

/// Implements [`clap::ValueEnum`] for a library enum: each variant with its spelling and help.
macro_rules! value_enum {
    ($ty:ident { $($variant:ident => $name:literal : $help:literal),+ $(,)? }) => {
        impl clap::ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                &[$($ty::$variant),+]
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                Some(match self {
                    $($ty::$variant => PossibleValue::new($name).help($help)),+
                })
            }
        }
    };
}

value_enum!(Channel {
    Gray => "gray": "The luminance (Rec. 709 weights) of a colour picture, or a grey picture itself",
    Red => "red": "Red",
    Green => "green": "Green",
    Blue => "blue": "Blue",
});

value_enum!(SpanRule {
    Any => "any": "Left to right or bottom to top",
    X => "x": "Left to right",
    Y => "y": "Bottom to top",
    Both => "both": "Left to right and bottom to top",
});

value_enum!(ForceModel {
    Site => "site": "Independent Exp(1) per particle: random site percolation",
    Contact => "contact": "Independent Exp(1) per contact, each particle's force the sum over its contacts",
});

value_enum!(PictureKind {
    Auto => "auto": "Try every model, keep the one that finds the most disks (bright-field for a --bright partner)",
    BrightField => "bright-field": "Disks bright, gaps dark",
    Polarized => "polarized": "Dark background; disks glow faintly or show fringes",
    LightField => "light-field": "Bright background, darker tinted or fringed disks (inverted, then as bright-field)",
});

value_enum!(Pictures {
    TwoPictures => "two-pictures": "Two grey pictures: bright field for the disks, polarized for the fringes",
    Rgb => "rgb": "One colour picture: bright field in red, fringes in green",
    WhiteLight => "white-light": "One colour photograph of a light-field polariscope in white light (tinted disks, coloured fringes); forces fitted with optics measured on it",
});

/// The polariscope's spelling ([`Polariscope`] lives in the simulator crate, where clap's trait
/// cannot be implemented for it from here).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PolariscopeArg {
    /// Crossed circular polarizers: I = I0 sin²(π N).
    DarkField,
    /// Parallel circular polarizers: I = I0 cos²(π N).
    BrightField,
}

impl From<Polariscope> for PolariscopeArg {
    fn from(p: Polariscope) -> Self {
        match p {
            Polariscope::DarkField => PolariscopeArg::DarkField,
            Polariscope::BrightField => PolariscopeArg::BrightField,
        }
    }
}

impl From<PolariscopeArg> for Polariscope {
    fn from(p: PolariscopeArg) -> Self {
        match p {
            PolariscopeArg::DarkField => Polariscope::DarkField,
            PolariscopeArg::BrightField => Polariscope::BrightField,
        }
    }
}
