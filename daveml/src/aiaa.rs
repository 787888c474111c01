//! What the standard's names mean to a reader that maps a model's variables onto its own
//! conventions: which variable is a control surface, and its positive sense from its `sign`
//! words. A vehicle reads its aerodynamic model's surface inputs through it, and a control law
//! its surface outputs, so that the two agree on every sense.
//!
//! Reference: ANSI/AIAA S-119-2011, annex A (the standard variable names: `elevatorDeflection`,
//! `aileronDeflection`, `rudderDeflection`, with the sense in `sign`); NASA's F-16 package
//! (TM-2003-212145) names them `el`, `ail`, `rdr`.

use crate::model::Variable;

/// A control-surface channel, in the reader's order: the elevator, the ailerons, the rudder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Elevator = 0,
    Aileron = 1,
    Rudder = 2,
}

/// A surface a model may give or take: its standard name, the F-16's id, the `sign` words of the
/// reader's sense (an empty `sign` is the reader's) and of the opposite one, and the reader's
/// sense in words.
struct Surface {
    channel: Channel,
    name: &'static str,
    id: &'static str,
    same: &'static [&'static str],
    opposite: &'static [&'static str],
    sense: &'static str,
}

/// The reader's senses: elevator trailing edge down, ailerons for a right roll (left trailing
/// edge down), rudder trailing edge left.
const SURFACES: [Surface; 3] = [
    Surface {
        channel: Channel::Elevator,
        name: "elevatorDeflection",
        id: "el",
        same: &["", "trailing edge down", "TED", "+TED", "+ted", "ted"],
        opposite: &["trailing edge up", "TEU", "+TEU"],
        sense: "trailing edge down",
    },
    Surface {
        channel: Channel::Aileron,
        name: "aileronDeflection",
        id: "ail",
        same: &["", "right roll", "roll right", "RWD", "+RWD", "right wing down"],
        opposite: &["left roll", "roll left", "LWD", "+LWD", "left wing down"],
        sense: "for a right roll (left trailing edge down)",
    },
    Surface {
        channel: Channel::Rudder,
        name: "rudderDeflection",
        id: "rdr",
        same: &["", "trailing edge left", "TEL", "+TEL", "nose left"],
        opposite: &["trailing edge right", "TER", "+TER", "nose right"],
        sense: "trailing edge left",
    },
];

/// A surface variable as the reader takes it: its channel, whether it is in degrees (else
/// radians), and its sense against the reader's (1 or −1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceVariable {
    pub channel: Channel,
    pub degrees: bool,
    pub sense: f64,
}

impl SurfaceVariable {
    /// The reader's value (radians, its sense) of the model's `value`.
    pub fn to_reader_rad(&self, value: f64) -> f64 {
        self.sense * if self.degrees { value.to_radians() } else { value }
    }

    /// The model's value of the reader's `rad`.
    pub fn from_reader_rad(&self, rad: f64) -> f64 {
        let v = self.sense * rad;
        if self.degrees {
            v.to_degrees()
        } else {
            v
        }
    }
}

/// Why a surface variable cannot be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SurfaceError {
    /// Its unit is neither degrees nor radians.
    Units { allowed: &'static str },
    /// Its `sign` names neither the reader's sense nor the opposite one.
    Sign { allowed: &'static str },
}

/// Whether `v` is a control surface (by its standard name or the F-16's id), and how to read it.
pub fn surface(v: &Variable) -> Result<Option<SurfaceVariable>, SurfaceError> {
    let Some(s) = SURFACES.iter().find(|s| v.id == s.name || v.name == s.name || v.id == s.id) else { return Ok(None) };
    let degrees = v.units.starts_with("deg");
    if !degrees && !v.units.starts_with("rad") {
        return Err(SurfaceError::Units { allowed: "rad or deg" });
    }
    let sense = if s.same.contains(&v.sign.as_str()) {
        1.0
    } else if s.opposite.contains(&v.sign.as_str()) {
        -1.0
    } else {
        return Err(SurfaceError::Sign { allowed: s.sense });
    };
    Ok(Some(SurfaceVariable { channel: s.channel, degrees, sense }))
}
