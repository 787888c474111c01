//! Mass and inertia of the X-15.
//!
//! Inertia varies with gross weight along the manufacturer's curves reproduced in NASA TN D-2532
//! fig. 3 (YLR99, power on; power off within ~2 %). Ixz is ∫xz dm in body axes with z down, as
//! TN D-2532 defines it (negative for the X-15: the principal x axis lies above the body x axis
//! at the nose). The weight is either constant (the paper's case; see [`MassModel`]) or falls as
//! the XLR-99 burns propellant, with inertia following the same curves.

use crate::error::{check_range, FlightError};
use crate::interp::{CurveSet, Grid};
use crate::units::G0_FPS2;
use std::sync::OnceLock;

/// Weight breakpoints of TN D-2532 fig. 3, lb.
const WEIGHT_LB: [f64; 7] = [14_000.0, 16_000.0, 20_000.0, 24_000.0, 28_000.0, 32_000.0, 33_500.0];
const IX: [f64; 7] = [3_600.0, 3_800.0, 4_150.0, 4_500.0, 4_850.0, 5_200.0, 5_350.0];
const IY: [f64; 7] = [86_000.0, 88_500.0, 90_500.0, 94_000.0, 101_000.0, 110_000.0, 114_000.0];
const IZ: [f64; 7] = [86_000.0, 89_500.0, 92_500.0, 96_000.0, 103_500.0, 112_000.0, 116_000.0];
const IXZ: [f64; 7] = [-650.0, -700.0, -700.0, -700.0, -700.0, -700.0, -750.0];

/// Weight range of the inertia data, lb.
pub const WEIGHT_RANGE_LB: (f64, f64) = (WEIGHT_LB[0], WEIGHT_LB[6]);

/// Burnout weight of the NASA CR-2144 M 2 / 60,000 ft point, lb: the default constant weight
/// (the paper's case holds mass constant; it does not say at which weight).
pub const DEFAULT_WEIGHT_LB: f64 = 15_560.0;

/// Mass properties at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    pub weight_lb: f64,
    pub ix_slug_ft2: f64,
    pub iy_slug_ft2: f64,
    pub iz_slug_ft2: f64,
    /// ∫xz dm, body z down.
    pub ixz_slug_ft2: f64,
}

impl MassProperties {
    /// Mass, slug.
    pub fn mass_slug(&self) -> f64 {
        self.weight_lb / G0_FPS2
    }

    /// 1/mass, 1/slug, in one division (1/mass_slug() would take two).
    #[inline(always)]
    pub fn inverse_mass_per_slug(&self) -> f64 {
        G0_FPS2 / self.weight_lb
    }

    /// From TN D-2532 fig. 3 at a gross weight inside [`WEIGHT_RANGE_LB`] (held at the ends).
    /// A burning run calls this in every evaluation, so the four curves are built once. Not
    /// inlined: a constant-mass run never calls it, and inlined it would lengthen the model's
    /// hot code.
    #[inline(never)]
    pub fn x15_at_weight(weight_lb: f64) -> Self {
        static INERTIA: OnceLock<CurveSet> = OnceLock::new();
        let set = INERTIA.get_or_init(|| CurveSet::new(Grid::new(&WEIGHT_LB), &[IX, IY, IZ, IXZ].map(|t| t.to_vec())));
        let mut i = [0.0; 4];
        set.eval_into(weight_lb, &mut i);
        Self { weight_lb, ix_slug_ft2: i[0], iy_slug_ft2: i[1], iz_slug_ft2: i[2], ixz_slug_ft2: i[3] }
    }

    /// The X-15 at a user-given weight, which must lie inside the inertia data.
    pub fn x15_checked(weight_lb: f64) -> Result<Self, FlightError> {
        check_range("weight_lb", weight_lb, WEIGHT_RANGE_LB.0, WEIGHT_RANGE_LB.1, "lb (inertia data of NASA TN D-2532 fig. 3)")?;
        Ok(Self::x15_at_weight(weight_lb))
    }

    /// Whether every property is finite and physically possible (positive mass, a positive
    /// definite inertia tensor satisfying the triangle inequalities).
    pub fn is_physical(&self) -> bool {
        let (ix, iy, iz, ixz) = (self.ix_slug_ft2, self.iy_slug_ft2, self.iz_slug_ft2, self.ixz_slug_ft2);
        [self.weight_lb, ix, iy, iz, ixz].iter().all(|v| v.is_finite())
            && self.weight_lb > 0.0
            && ix > 0.0
            && iy > 0.0
            && iz > 0.0
            && ix * iz > ixz * ixz
            && ix + iy >= iz
            && iy + iz >= ix
            && ix + iz >= iy
    }
}

/// How mass evolves during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MassModel {
    /// Weight and inertia fixed (the paper's case); propellant burn is not tracked.
    Constant(MassProperties),
    /// Weight falls with propellant flow from `initial_weight_lb` down to `burnout_weight_lb`,
    /// when the engine can no longer run; inertia follows TN D-2532 fig. 3.
    Burning { initial_weight_lb: f64, burnout_weight_lb: f64 },
}

impl MassModel {
    /// Constant mass at a weight, with the X-15's inertia for that weight.
    pub fn constant_x15(weight_lb: f64) -> Self {
        MassModel::Constant(MassProperties::x15_at_weight(weight_lb))
    }

    /// Weight at the start of a run (and of trim), lb.
    pub fn initial_weight_lb(&self) -> f64 {
        match self {
            MassModel::Constant(m) => m.weight_lb,
            MassModel::Burning { initial_weight_lb, .. } => *initial_weight_lb,
        }
    }

    /// Mass properties given the current weight (the state carries it).
    #[inline(always)]
    pub fn at(&self, weight_lb: f64) -> MassProperties {
        match self {
            MassModel::Constant(m) => *m,
            MassModel::Burning { .. } => MassProperties::x15_at_weight(weight_lb),
        }
    }

    /// Whether the engine still has propellant at this weight.
    pub fn has_propellant(&self, weight_lb: f64) -> bool {
        match self {
            MassModel::Constant(_) => true,
            MassModel::Burning { burnout_weight_lb, .. } => weight_lb > *burnout_weight_lb,
        }
    }

    /// Whether the weight changes as the engine burns.
    pub fn burns(&self) -> bool {
        matches!(self, MassModel::Burning { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_fig3_points_and_is_physical() {
        let m = MassProperties::x15_at_weight(24_000.0);
        assert_eq!((m.ix_slug_ft2, m.iy_slug_ft2, m.iz_slug_ft2), (4_500.0, 94_000.0, 96_000.0));
        for w in [14_000.0, 15_560.0, 22_000.0, 33_500.0] {
            assert!(MassProperties::x15_at_weight(w).is_physical());
        }
        // Between the points: the PCHIP of fig. 3's points, as a one-off interpolant gives it.
        for w in [15_000.0, 15_560.0, 21_000.0, 33_000.0] {
            let at = |t: &[f64; 7]| crate::interp::Pchip::new(&WEIGHT_LB, t).eval(w).0;
            let m = MassProperties::x15_at_weight(w);
            for (got, want) in [m.ix_slug_ft2, m.iy_slug_ft2, m.iz_slug_ft2, m.ixz_slug_ft2].into_iter().zip([at(&IX), at(&IY), at(&IZ), at(&IXZ)]) {
                assert!((got - want).abs() <= 1e-15 * want.abs(), "{w} lb: {got} vs {want}");
            }
        }
        let bad = MassProperties { weight_lb: -1.0, ..m };
        assert!(!bad.is_physical());
    }
}
