//! The command line's choices: clap's value enums, each mapped onto the model's own plain enum,
//! so the library below carries no command line. The help each value prints is its doc here.

use clap::ValueEnum;

use crate::{capture, interaction::uphold, tables};

/// How the vessel functions are evaluated (`--method`, `--vessel-functions`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// The exact f64 geometry (the reference).
    Exact,
    /// The paper's trilinear table (`lut` is accepted for it).
    #[value(alias = "lut")]
    PaperLut,
    /// The closed hull's Hermite table, clamped at the exact overflow point, with stiff cells
    /// answered exactly (error at most one particle, 1/N cc).
    HullLut,
}

impl From<Method> for tables::Method {
    fn from(m: Method) -> Self {
        match m {
            Method::Exact => tables::Method::Exact,
            Method::PaperLut => tables::Method::PaperLut,
            Method::HullLut => tables::Method::HullLut,
        }
    }
}

/// Which uphold solver runs (`--uphold`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Uphold {
    /// Bracketed Newton on F(s): cannot diverge, a few iterations even when stiff.
    Newton,
    /// The paper's Eq. 18: H ← h₂(V₂ + Σ v⁺ᵢ(C₂y + H − Cᵢy)).
    FixedPoint,
}

impl From<Uphold> for uphold::Method {
    fn from(m: Uphold) -> Self {
        match m {
            Uphold::Newton => uphold::Method::Newton,
            Uphold::FixedPoint => uphold::Method::FixedPoint,
        }
    }
}

/// Lengths in a capture file (`--units`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Units {
    /// Metres.
    M,
    /// Centimetres.
    Cm,
    /// Millimetres.
    Mm,
}

impl From<Units> for capture::Units {
    fn from(u: Units) -> Self {
        match u {
            Units::M => capture::Units::M,
            Units::Cm => capture::Units::Cm,
            Units::Mm => capture::Units::Mm,
        }
    }
}

/// Which axis is up in a capture file (`--up`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Up {
    /// y up (decant's own, VR runtimes).
    Y,
    /// z up, right-handed (robots, most trackers): (x, y, z) becomes decant's (x, z, −y).
    Z,
}

impl From<Up> for capture::Up {
    fn from(u: Up) -> Self {
        match u {
            Up::Y => capture::Up::Y,
            Up::Z => capture::Up::Z,
        }
    }
}

/// Angles in a capture file (`--angles`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Angles {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

impl From<Angles> for capture::Angles {
    fn from(a: Angles) -> Self {
        match a {
            Angles::Rad => capture::Angles::Rad,
            Angles::Deg => capture::Angles::Deg,
        }
    }
}

/// Quaternion component order in a capture file (`--quaternion-order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum QuaternionOrder {
    /// w first.
    Wxyz,
    /// w last.
    Xyzw,
}

impl From<QuaternionOrder> for capture::QuaternionOrder {
    fn from(o: QuaternionOrder) -> Self {
        match o {
            QuaternionOrder::Wxyz => capture::QuaternionOrder::Wxyz,
            QuaternionOrder::Xyzw => capture::QuaternionOrder::Xyzw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value the command line offers names the model's value of the same name.
    #[test]
    fn each_choice_maps_onto_the_model_value_it_names() {
        for m in Method::value_variants() {
            let name = m.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(tables::Method::from(*m).name(), name);
        }
        for u in Uphold::value_variants() {
            let name = u.to_possible_value().unwrap().get_name().to_string();
            let model = serde_json::to_value(uphold::Method::from(*u)).unwrap();
            assert_eq!(model.as_str(), Some(name.as_str()));
        }
        let lengths: Vec<f64> = Units::value_variants().iter().map(|u| capture::Units::from(*u).cm()).collect();
        assert_eq!(lengths, [100.0, 1.0, 0.1]);
        assert_eq!(capture::Up::from(Up::Z).to_decant() * glam::DVec3::Z, glam::DVec3::Y);
        assert_eq!(capture::Angles::from(Angles::Deg), capture::Angles::Deg);
        assert_eq!(capture::QuaternionOrder::from(QuaternionOrder::Xyzw), capture::QuaternionOrder::Xyzw);
    }
}
