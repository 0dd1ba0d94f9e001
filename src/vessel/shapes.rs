//! Generated vessel shapes (the compact `"generate"` form of a vessel file).
//!
//! Each generator gives points in file coordinates (cm, +y up, mouth on top at y = 0 or y = height)
//! and the indices of the mouth ring. Rings are inscribed in the true surface.

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::DVec3;

/// A shape to generate, in cm.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Generate {
    /// A hemispherical bowl of `radius`, mouth (the rim circle) at y = 0, bottom pole at y = −radius.
    Hemisphere {
        /// Sphere radius, cm.
        radius: f64,
        /// Points around each ring (≥ 3).
        segments: usize,
        /// Rings from the rim to the pole, the pole excluded (≥ 1).
        rings: usize,
        /// How the mesh meets the sphere (default: vertices on it).
        #[serde(default)]
        fit: Fit,
    },
    /// An upright cylinder (cup): base at y = 0, mouth at y = `height`.
    Cylinder {
        /// Radius, cm.
        radius: f64,
        /// Height, cm.
        height: f64,
        /// Points around each ring (≥ 3).
        segments: usize,
    },
    /// A truncated cone (glass): base radius at y = 0, mouth radius at y = `height`.
    Frustum {
        /// Radius of the base, cm.
        bottom_radius: f64,
        /// Radius of the mouth, cm.
        top_radius: f64,
        /// Height, cm.
        height: f64,
        /// Points around each ring (≥ 3).
        segments: usize,
    },
    /// An open box [0, x] × [0, y] × [0, z], mouth on top (y = `size[1]`).
    Box {
        /// Edge lengths along x, y, z, cm.
        size: [f64; 3],
    },
}

/// How a generated curved mesh meets the true surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fit {
    /// Every vertex on the true surface (the mesh holds a little less).
    #[default]
    Inscribed,
    /// Vertices scaled about the centre so the mesh holds exactly the true volume.
    Volume,
}

/// Largest ring resolution accepted (keeps hulls and tables to a sane size).
pub const MAX_SEGMENTS: usize = 4096;

/// Most points a generated shape may have.
pub const MAX_POINTS: usize = 65_536;

fn ring(radius: f64, y: f64, segments: usize) -> impl Iterator<Item = DVec3> {
    (0..segments).map(move |k| {
        let a = TAU * k as f64 / segments as f64;
        DVec3::new(radius * a.cos(), y, -radius * a.sin())
    })
}

impl Generate {
    /// Check the parameters: `Err((field, problem, fix))` names what is wrong.
    pub fn validate(&self) -> Result<(), (String, String, String)> {
        let positive = |field: &str, x: f64| {
            if x.is_finite() && x > 0.0 && x <= 1e12 {
                Ok(())
            } else {
                Err((
                    field.to_string(),
                    format!("{} is not a length", crate::input::num(x)),
                    "give a finite length > 0 cm (at most 1e12)".to_string(),
                ))
            }
        };
        let count = |field: &str, n: usize, min: usize| {
            if (min..=MAX_SEGMENTS).contains(&n) {
                Ok(())
            } else {
                Err((field.to_string(), format!("{n} is out of range"), format!("use {min}..={MAX_SEGMENTS}")))
            }
        };
        match *self {
            Generate::Hemisphere { radius, segments, rings, .. } => {
                positive("generate.hemisphere.radius", radius)?;
                count("generate.hemisphere.segments", segments, 3)?;
                count("generate.hemisphere.rings", rings, 1)?;
                if segments * rings > MAX_POINTS {
                    return Err((
                        "generate.hemisphere".to_string(),
                        format!(
                            "{segments} segments × {rings} rings = {} points is more than decant builds hulls of",
                            segments * rings
                        ),
                        format!("keep segments × rings ≤ {MAX_POINTS} (128 × 32 already holds Vm within 0.5%)"),
                    ));
                }
                Ok(())
            }
            Generate::Cylinder { radius, height, segments } => {
                positive("generate.cylinder.radius", radius)?;
                positive("generate.cylinder.height", height)?;
                count("generate.cylinder.segments", segments, 3)
            }
            Generate::Frustum { bottom_radius, top_radius, height, segments } => {
                positive("generate.frustum.bottom_radius", bottom_radius)?;
                positive("generate.frustum.top_radius", top_radius)?;
                positive("generate.frustum.height", height)?;
                count("generate.frustum.segments", segments, 3)
            }
            Generate::Box { size } => {
                positive("generate.box.size[0]", size[0])?;
                positive("generate.box.size[1]", size[1])?;
                positive("generate.box.size[2]", size[2])
            }
        }
    }

    /// Points (file coordinates, cm) and the mouth's indices into them.
    pub fn points(&self) -> (Vec<DVec3>, Vec<usize>) {
        match *self {
            Generate::Hemisphere { radius, segments, rings, fit } => {
                let mut pts: Vec<DVec3> = Vec::new();
                for i in 0..rings {
                    let polar = FRAC_PI_2 * i as f64 / rings as f64; // 0 at the rim
                    pts.extend(ring(radius * polar.cos(), -radius * polar.sin(), segments));
                }
                pts.push(DVec3::new(0.0, -radius, 0.0));
                if fit == Fit::Volume
                    && let Ok((hull, _)) = super::hull::convex_hull(&pts)
                {
                    let k = (2.0 / 3.0 * std::f64::consts::PI * radius.powi(3) / hull.volume).cbrt();
                    pts.iter_mut().for_each(|p| *p *= k);
                }
                (pts, (0..segments).collect())
            }
            Generate::Cylinder { radius, height, segments } => {
                Generate::Frustum { bottom_radius: radius, top_radius: radius, height, segments }.points()
            }
            Generate::Frustum { bottom_radius, top_radius, height, segments } => {
                let mut pts: Vec<DVec3> = ring(top_radius, height, segments).collect();
                pts.extend(ring(bottom_radius, 0.0, segments));
                (pts, (0..segments).collect())
            }
            Generate::Box { size: [x, y, z] } => {
                let pts = vec![
                    DVec3::new(0.0, y, 0.0),
                    DVec3::new(x, y, 0.0),
                    DVec3::new(x, y, z),
                    DVec3::new(0.0, y, z),
                    DVec3::new(0.0, 0.0, 0.0),
                    DVec3::new(x, 0.0, 0.0),
                    DVec3::new(x, 0.0, z),
                    DVec3::new(0.0, 0.0, z),
                ];
                (pts, vec![0, 1, 2, 3])
            }
        }
    }
}
