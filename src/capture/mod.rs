//! Real captures in (issue 17): pose recordings in the units and frames that robots, trackers
//! and VR runtimes write, read into decant's convention (cm, y up, orientation as a quaternion,
//! vessel → world). The maths and the conventions are in `README.md` here.

pub mod euler;

use std::path::Path;

use glam::{DMat3, DQuat, DVec3};

use crate::input::{InputError, num};
use crate::pose::Pose;

pub use euler::Order;

/// Lengths in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// Metres.
    M,
    /// Centimetres.
    Cm,
    /// Millimetres.
    Mm,
}

impl Units {
    /// Centimetres per file unit.
    pub fn cm(self) -> f64 {
        match self {
            Units::M => 100.0,
            Units::Cm => 1.0,
            Units::Mm => 0.1,
        }
    }
}

/// Which axis is up in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Up {
    /// y up (decant's own, VR runtimes).
    Y,
    /// z up, right-handed (robots, most trackers): (x, y, z) becomes decant's (x, z, −y).
    Z,
}

impl Up {
    /// The proper rotation taking file axes to decant's.
    pub fn to_decant(self) -> DMat3 {
        match self {
            Up::Y => DMat3::IDENTITY,
            Up::Z => DMat3::from_cols(DVec3::X, -DVec3::Z, DVec3::Y), // x→x, y→−z, z→y
        }
    }
}

/// Angles in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Angles {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

/// Quaternion component order in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuaternionOrder {
    /// w first.
    Wxyz,
    /// w last.
    Xyzw,
}

/// A column named by its header or by its 0-based index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column(pub String);

/// How orientation is written.
#[derive(Clone, Debug, PartialEq)]
pub enum Orientation {
    /// Three Euler angle columns.
    Euler {
        /// The columns, in `order`'s axis order.
        columns: [Column; 3],
        /// The order.
        order: Order,
        /// Their units.
        angles: Angles,
    },
    /// Four quaternion columns.
    Quaternion {
        /// The columns, in `order`.
        columns: [Column; 4],
        /// The component order.
        order: QuaternionOrder,
    },
}

/// What a capture file is.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The time column (seconds), or `None` with `rate`.
    pub time: Option<Column>,
    /// Samples per second when there is no time column.
    pub rate: Option<f64>,
    /// The position columns.
    pub position: [Column; 3],
    /// Their units.
    pub units: Units,
    /// Which axis is up.
    pub up: Up,
    /// The orientation.
    pub orientation: Orientation,
    /// Positions and orientations relative to the first sample (in world axes).
    pub relative: bool,
    /// Added to every position, cm, decant's axes.
    pub offset: DVec3,
}

/// A capture read into decant's convention.
#[derive(Clone, Debug, PartialEq)]
pub struct Capture {
    /// Sample times, s (from 0 at the first sample when a rate is given).
    pub times: Vec<f64>,
    /// Poses: C in cm (decant's axes), orientation vessel → world.
    pub poses: Vec<Pose>,
    /// Euler angle wrap-arounds unwrapped (where a column jumped by more than π), over the columns.
    pub unwrapped: usize,
    /// Quaternions whose sign was flipped to keep it continuous.
    pub flipped: usize,
}

/// What a capture holds: the importer's report.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Report {
    /// Samples.
    pub samples: usize,
    /// Duration, s.
    pub duration_s: f64,
    /// Sampling rate (from the median interval), Hz.
    pub rate_hz: f64,
    /// The largest jump in position between samples, cm, and the time it ends at, s.
    pub largest_step_cm: f64,
    /// Its time, s.
    pub largest_step_at_s: f64,
    /// The largest turn between samples, degrees, and the time it ends at, s.
    pub largest_turn_deg: f64,
    /// Its time, s.
    pub largest_turn_at_s: f64,
    /// The least and most tilt the held vessel reaches (its y axis from world up), degrees.
    pub tilt_deg: [f64; 2],
    /// Euler wrap-arounds unwrapped.
    pub unwrapped: usize,
    /// Quaternion signs flipped for continuity.
    pub flipped: usize,
}

fn bad(file: &Path, at: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> InputError {
    InputError::new(Some(file), at, problem, fix)
}

/// Read `file` (CSV with a header line) as `layout` says.
pub fn read(file: &Path, layout: &Layout) -> Result<Capture, InputError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| bad(file, "", format!("cannot read the capture: {e}"), "give the path of a CSV file"))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) =
        lines.next().ok_or_else(|| bad(file, "", "the file is empty", "give a CSV with a header line"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = |c: &Column, option: &str| -> Result<usize, InputError> {
        if let Some(k) = names.iter().position(|n| *n == c.0) {
            return Ok(k);
        }
        match c.0.parse::<usize>() {
            Ok(k) if k < names.len() => Ok(k),
            _ => Err(bad(
                file,
                format!("line 1 ({option})"),
                format!("there is no column `{}`", c.0),
                format!(
                    "name a column of the header ({}) or give a 0-based index below {}",
                    names.join(", "),
                    names.len()
                ),
            )),
        }
    };
    let time = layout.time.as_ref().map(|c| index(c, "--time")).transpose()?;
    let pos = [
        index(&layout.position[0], "--position")?,
        index(&layout.position[1], "--position")?,
        index(&layout.position[2], "--position")?,
    ];
    let orient: Vec<usize> = match &layout.orientation {
        Orientation::Euler { columns, .. } => columns.iter().map(|c| index(c, "--euler")).collect::<Result<_, _>>()?,
        Orientation::Quaternion { columns, .. } => {
            columns.iter().map(|c| index(c, "--quaternion")).collect::<Result<_, _>>()?
        }
    };
    let (map, scale) = (layout.up.to_decant(), layout.units.cm());
    let map_q = DQuat::from_mat3(&map);
    let mut out = Capture { times: Vec::new(), poses: Vec::new(), unwrapped: 0, flipped: 0 };
    let mut last_angles: Option<[f64; 3]> = None;
    let mut wraps = [0.0f64; 3];
    let mut last_q: Option<DQuat> = None;
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let value = |k: usize| -> Result<f64, InputError> {
            let at = format!("line {}, column {k} (`{}`)", n + 1, names.get(k).copied().unwrap_or("?"));
            let f = fields.get(k).ok_or_else(|| {
                bad(
                    file,
                    &at,
                    format!("the line has {} fields, the header {}", fields.len(), names.len()),
                    "give every column on every line",
                )
            })?;
            let v: f64 =
                f.parse().map_err(|_| bad(file, &at, format!("`{f}` is not a number"), "write decimal numbers"))?;
            if !v.is_finite() {
                return Err(bad(file, &at, format!("`{f}` is not a finite number"), "remove or repair the sample"));
            }
            Ok(v)
        };
        let t = match time {
            Some(k) => value(k)?,
            None => out.times.len() as f64 / layout.rate.unwrap_or(1.0),
        };
        if let Some(&prev) = out.times.last()
            && t <= prev
        {
            let at = format!(
                "line {}, column {} (`{}`)",
                n + 1,
                time.unwrap_or(0),
                names.get(time.unwrap_or(0)).copied().unwrap_or("?")
            );
            return Err(bad(
                file,
                at,
                format!("time {} s is not after the previous sample's {} s", num(t), num(prev)),
                "samples must be in increasing time (sort the file, or drop the repeated sample)",
            ));
        }
        let p = DVec3::new(value(pos[0])?, value(pos[1])?, value(pos[2])?);
        let q = match &layout.orientation {
            Orientation::Euler { order, angles, .. } => {
                let unit = if *angles == Angles::Deg { std::f64::consts::PI / 180.0 } else { 1.0 };
                let mut a = [value(orient[0])? * unit, value(orient[1])? * unit, value(orient[2])? * unit];
                // Unwrap: each column keeps the multiple of 2π that brings it nearest the last.
                for k in 0..3 {
                    a[k] += wraps[k];
                    if let Some(prev) = last_angles {
                        let turns = ((a[k] - prev[k]) / std::f64::consts::TAU).round();
                        if turns != 0.0 {
                            wraps[k] -= turns * std::f64::consts::TAU;
                            a[k] -= turns * std::f64::consts::TAU;
                            out.unwrapped += 1;
                        }
                    }
                }
                last_angles = Some(a);
                order.rotation(a)
            }
            Orientation::Quaternion { order, .. } => {
                let c = [value(orient[0])?, value(orient[1])?, value(orient[2])?, value(orient[3])?];
                let q = match order {
                    QuaternionOrder::Wxyz => DQuat::from_xyzw(c[1], c[2], c[3], c[0]),
                    QuaternionOrder::Xyzw => DQuat::from_xyzw(c[0], c[1], c[2], c[3]),
                };
                if !(q.length() > 1e-9) {
                    let at = format!("line {} (--quaternion)", n + 1);
                    return Err(bad(
                        file,
                        at,
                        "the quaternion has zero length",
                        "give a rotation quaternion (any length but 0)",
                    ));
                }
                q.normalize()
            }
        };
        // Sign continuity (q and −q are one rotation; a flip would slerp the long way round).
        let q = match last_q {
            Some(prev) if prev.dot(q) < 0.0 => {
                out.flipped += 1;
                -q
            }
            _ => q,
        };
        last_q = Some(q);
        out.times.push(t);
        out.poses.push(Pose { center: map * (p * scale), rotation: map_q * q * map_q.inverse() });
    }
    if out.times.is_empty() {
        return Err(bad(file, "", "the file has a header and no samples", "give at least one sample line"));
    }
    if layout.relative {
        let (c0, q0) = (out.poses[0].center, out.poses[0].rotation);
        for p in &mut out.poses {
            p.center -= c0;
            p.rotation = (p.rotation * q0.inverse()).normalize();
        }
    }
    for p in &mut out.poses {
        p.center += layout.offset;
    }
    Ok(out)
}

impl Capture {
    /// The same motion at `rate` Hz from the first sample to the last (centre linear, orientation
    /// by slerp, as a session interpolates a recording).
    pub fn resampled(&self, rate: f64) -> Capture {
        let track = self.track();
        let (t0, t1) = (self.times[0], *self.times.last().unwrap());
        let n = ((t1 - t0) * rate + 1e-9).floor() as usize;
        let times: Vec<f64> = (0..=n).map(|k| t0 + k as f64 / rate).collect();
        let mut poses: Vec<Pose> = times.iter().map(|&t| track.at(t)).collect();
        for k in 1..poses.len() {
            if poses[k].rotation.dot(poses[k - 1].rotation) < 0.0 {
                poses[k].rotation = -poses[k].rotation;
            }
        }
        Capture { times, poses, ..self.clone() }
    }

    /// As a pose track.
    pub fn track(&self) -> crate::pose::PoseTrack {
        crate::pose::PoseTrack {
            times: self.times.clone(),
            poses: self.poses.clone(),
            source: crate::pose::PoseSource::Scripted,
            spline: None,
        }
    }

    /// What it holds.
    pub fn report(&self) -> Report {
        let n = self.times.len();
        let mut dts: Vec<f64> = self.times.windows(2).map(|w| w[1] - w[0]).collect();
        dts.sort_by(f64::total_cmp);
        let median = if dts.is_empty() { 0.0 } else { dts[dts.len() / 2] };
        let (mut step, mut step_at, mut turn, mut turn_at) = (0.0f64, self.times[0], 0.0f64, self.times[0]);
        for k in 1..n {
            let d = self.poses[k].center.distance(self.poses[k - 1].center);
            if d > step {
                (step, step_at) = (d, self.times[k]);
            }
            let a = self.poses[k].rotation.angle_between(self.poses[k - 1].rotation).to_degrees();
            if a > turn {
                (turn, turn_at) = (a, self.times[k]);
            }
        }
        let tilts = self.poses.iter().map(|p| (p.rotation * DVec3::Y).angle_between(DVec3::Y).to_degrees());
        let tilt = tilts.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], t| [lo.min(t), hi.max(t)]);
        Report {
            samples: n,
            duration_s: self.times[n - 1] - self.times[0],
            rate_hz: if median > 0.0 { 1.0 / median } else { 0.0 },
            largest_step_cm: step,
            largest_step_at_s: step_at,
            largest_turn_deg: turn,
            largest_turn_at_s: turn_at,
            tilt_deg: tilt,
            unwrapped: self.unwrapped,
            flipped: self.flipped,
        }
    }

    /// decant's pose CSV: `t,x,y,z,qw,qx,qy,qz`, every number as written back exactly.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
        for (t, p) in self.times.iter().zip(&self.poses) {
            let (c, q) = (p.center, p.rotation);
            s += &format!("{t:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n", c.x, c.y, c.z, q.w, q.x, q.y, q.z);
        }
        s
    }
}
