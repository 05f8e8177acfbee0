//! Exact angles: [`Deg`], degrees held in thousandths (millidegrees).
//!
//! The lowest layer of the model: every other module may use it, it uses none.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A turn of `milli` millidegrees the short way round: in (−180°, 180°].
pub fn short_way(milli: i64) -> i64 {
    let turn = i64::from(Deg::TURN);
    let d = milli.rem_euclid(turn);
    if 2 * d > turn {
        d - turn
    } else {
        d
    }
}

/// One grid step of `g` degrees, millidegrees.
pub fn grid_milli(g: u16) -> u32 {
    u32::from(g) * Deg::MILLI
}

/// An angle in degrees, held exactly in thousandths of a degree (millidegrees),
/// in `0..360°`. Grid angles are whole degrees; an off-grid start
/// ([`crate::offgrid`]) and the partial moves from it carry any millidegree.
/// Written (JSON, KB) as an integer when whole (`270`), else as a decimal
/// number with at most three decimals (`37.5`), so grid plans read as before.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Deg(u32);

/// As written (`270`, `37.5`): logs and messages print configurations as
/// `[90, 180, 217.5]`, the same text as for grid degrees.
impl fmt::Debug for Deg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl Deg {
    /// Millidegrees per degree.
    pub const MILLI: u32 = 1000;
    /// Millidegrees per full turn.
    pub const TURN: u32 = 360 * Self::MILLI;

    /// A whole-degree angle (taken modulo 360).
    pub const fn whole(degrees: u16) -> Self {
        Deg((degrees % 360) as u32 * Self::MILLI)
    }

    /// An angle from millidegrees (taken modulo a full turn).
    pub fn from_milli(milli: i64) -> Self {
        Deg(milli.rem_euclid(i64::from(Self::TURN)) as u32)
    }

    /// The nearest millidegree to `degrees` (taken modulo a full turn).
    pub fn nearest(degrees: f64) -> Self {
        Self::from_milli((degrees * f64::from(Self::MILLI)).round() as i64)
    }

    pub fn milli(self) -> u32 {
        self.0
    }

    /// The angle in whole degrees, when it is one.
    pub fn as_whole(self) -> Option<u16> {
        self.0
            .is_multiple_of(Self::MILLI)
            .then_some((self.0 / Self::MILLI) as u16)
    }

    pub fn degrees(self) -> f64 {
        f64::from(self.0) / f64::from(Self::MILLI)
    }

    pub fn radians(self) -> f64 {
        self.degrees().to_radians()
    }

    /// Reads `270`, `37.5` or `0.125` (at most three decimals, in 0..360).
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("{text:?} is not an angle in degrees (0 to 359.999, at most three decimals)");
        let (whole, frac) = text.split_once('.').unwrap_or((text, ""));
        if whole.is_empty() || !whole.bytes().all(|b| b.is_ascii_digit()) || frac.len() > 3 {
            return Err(bad());
        }
        if !frac.bytes().all(|b| b.is_ascii_digit()) || (text.contains('.') && frac.is_empty()) {
            return Err(bad());
        }
        let w: u32 = whole.parse().map_err(|_| bad())?;
        let f: u32 = format!("{frac:0<3}").parse().map_err(|_| bad())?;
        if w >= 360 {
            return Err(bad());
        }
        Ok(Deg(w * Self::MILLI + f))
    }
}

/// Equal to a whole number of degrees.
impl PartialEq<u16> for Deg {
    fn eq(&self, degrees: &u16) -> bool {
        self.as_whole() == Some(*degrees)
    }
}

impl PartialEq<Deg> for u16 {
    fn eq(&self, d: &Deg) -> bool {
        d == self
    }
}

impl From<Deg> for f64 {
    fn from(d: Deg) -> f64 {
        d.degrees()
    }
}

impl From<u16> for Deg {
    fn from(degrees: u16) -> Self {
        Self::whole(degrees)
    }
}

impl fmt::Display for Deg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (w, m) = (self.0 / Self::MILLI, self.0 % Self::MILLI);
        if m == 0 {
            write!(f, "{w}")
        } else {
            let frac = format!("{m:03}");
            write!(f, "{w}.{}", frac.trim_end_matches('0'))
        }
    }
}

impl Serialize for Deg {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.as_whole() {
            Some(w) => s.serialize_u16(w),
            None => s.serialize_f64(self.degrees()),
        }
    }
}

impl<'de> Deserialize<'de> for Deg {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let x = f64::deserialize(d)?;
        let milli = x * f64::from(Self::MILLI);
        if !(0.0..f64::from(Self::TURN) - 0.5).contains(&milli) || (milli - milli.round()).abs() > 1e-6 {
            return Err(serde::de::Error::custom(format!(
                "{x} is not an angle in degrees in 0..360 with at most three decimals"
            )));
        }
        Ok(Deg(milli.round() as u32))
    }
}
