//! U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), 0 to 86 km geometric altitude.
//!
//! The standard is defined on *geopotential* altitude H = r₀·z/(r₀ + z) with the effective
//! Earth radius r₀ = 6 356.766 km: temperature is piecewise linear in H (seven layers) and
//! pressure follows the hydrostatic equation layer by layer. Between 80 and 86 km the mean
//! molecular weight starts to fall; the standard tabulates the ratio M/M₀ (its Table 8), which
//! lowers the kinetic temperature by up to 0.04 % while pressure, density and sound speed follow
//! the molecular-scale temperature T_M. Both effects are implemented here.
//!
//! Computation is in SI as the standard states it; the public API takes feet and returns
//! US customary values (plus kelvin).

use crate::units::{FT_PER_M, M_PER_FT, PSF_PER_PA, SLUG_FT3_PER_KG_M3};

/// Effective Earth radius of the standard, m (also used by [`crate::earth`] for gravity).
pub const R0_M: f64 = 6_356_766.0;
/// Upper limit of this model: 86 km geometric (84.852 km geopotential), in feet.
pub const MAX_ALTITUDE_FT: f64 = 86_000.0 * FT_PER_M;
/// Lowest altitude accepted: the standard's tables start at −5 km; the model is used above sea level
/// but allows a little below for numerical perturbations.
pub const MIN_ALTITUDE_FT: f64 = -5_000.0 * FT_PER_M;

const G0: f64 = 9.806_65; // m/s²
const R_STAR: f64 = 8_314.32; // J/(kmol·K), the standard's value
const M0: f64 = 28.964_4; // kg/kmol, sea-level mean molecular weight
const GAMMA: f64 = 1.4;
const GMR: f64 = G0 * M0 / R_STAR; // K/m, the hydrostatic constant

/// Layer base geopotential altitudes (m) and lapse rates (K/m), USSA-1976 Table 4.
const H_BASE: [f64; 8] = [0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0];
const LAPSE: [f64; 7] = [-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002];

/// Molecular-weight ratio M/M₀ vs geometric altitude 80–86 km, USSA-1976 Table 8.
const MW_RATIO_Z_M: [f64; 13] = [80_000.0, 80_500.0, 81_000.0, 81_500.0, 82_000.0, 82_500.0, 83_000.0, 83_500.0, 84_000.0, 84_500.0, 85_000.0, 85_500.0, 86_000.0];
const MW_RATIO: [f64; 13] = [1.000_000, 0.999_996, 0.999_989, 0.999_971, 0.999_941, 0.999_909, 0.999_870, 0.999_829, 0.999_786, 0.999_741, 0.999_694, 0.999_641, 0.999_579];

/// Base temperatures (K) and pressures (Pa) of each layer, derived once from sea level
/// (computed at first use because `powf`/`exp` are not `const`).
struct Bases {
    t: [f64; 8],
    p: [f64; 8],
}

fn layer_bases() -> &'static Bases {
    static BASES: std::sync::OnceLock<Bases> = std::sync::OnceLock::new();
    BASES.get_or_init(|| {
        let mut b = Bases { t: [0.0; 8], p: [0.0; 8] };
        b.t[0] = 288.15;
        b.p[0] = 101_325.0;
        for i in 0..7 {
            let dh = H_BASE[i + 1] - H_BASE[i];
            b.t[i + 1] = b.t[i] + LAPSE[i] * dh;
            b.p[i + 1] = layer_pressure(b.p[i], b.t[i], LAPSE[i], dh);
        }
        b
    })
}

fn layer_pressure(p_base: f64, t_base: f64, lapse: f64, dh: f64) -> f64 {
    if lapse == 0.0 {
        p_base * (-GMR * dh / t_base).exp()
    } else {
        p_base * (t_base / (t_base + lapse * dh)).powf(GMR / lapse)
    }
}

/// The state of the air at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    /// Kinetic temperature, K.
    pub temperature_k: f64,
    /// Static pressure, lbf/ft².
    pub pressure_psf: f64,
    /// Density, slug/ft³.
    pub density_slug_ft3: f64,
    /// Speed of sound, ft/s.
    pub sound_speed_fps: f64,
    /// 1 / speed of sound, s/ft: Mach number per ft/s. Tabulated in its own right so that Mach,
    /// on which every aerodynamic table waits, costs a multiplication rather than a division.
    pub inverse_sound_speed_s_per_ft: f64,
}

/// Geopotential altitude (m) of a geometric altitude (m).
pub fn geopotential_m(geometric_m: f64) -> f64 {
    R0_M * geometric_m / (R0_M + geometric_m)
}

/// The standard atmosphere at a geometric altitude in feet.
///
/// Outside [`MIN_ALTITUDE_FT`, `MAX_ALTITUDE_FT`] the altitude is clamped to the nearest bound
/// (the caller flags that; see [`in_range`]), so the result is always finite.
///
/// Read from a table of the standard's own formulas ([`exact_at_altitude_ft`]) built at first
/// use: cubic Hermite segments every [`TABLE_STEP_M`] of geopotential altitude, with the exact
/// values and slopes at both ends, and the layer boundaries on segment ends so that each
/// segment lies inside one layer and the lapse-rate kinks are reproduced exactly. It agrees
/// with the formulas to 1e-9 (relative) everywhere and is C¹ inside each layer, as they are.
/// Why a table: the formulas need an `exp` or a `powf` per call, and the plant calls this four
/// times per RK4 step; that was a tenth of the whole model's cost.
#[inline]
pub fn at_altitude_ft(altitude_ft: f64) -> Air {
    let z = altitude_ft.clamp(MIN_ALTITUDE_FT, MAX_ALTITUDE_FT) * M_PER_FT;
    let h = geopotential_m(z);
    let [t_molecular, p, rho, a, inverse_a] = table().at(h);
    air(z, [t_molecular, p, rho, a, inverse_a])
}

/// The standard atmosphere from its formulas (one `exp` or `powf` per call), the reference that
/// [`at_altitude_ft`]'s table is built from and tested against.
pub fn exact_at_altitude_ft(altitude_ft: f64) -> Air {
    let z = altitude_ft.clamp(MIN_ALTITUDE_FT, MAX_ALTITUDE_FT) * M_PER_FT;
    air(z, exact_si(geopotential_m(z)))
}

/// In SI at geopotential altitude `h` (m): molecular-scale temperature T_M (K), pressure (Pa),
/// density (kg/m³), speed of sound (m/s) and its inverse (s/m).
fn exact_si(h: f64) -> [f64; 5] {
    exact_in_layer(h, layer_of(h))
}

/// The layer (0–6) that geopotential altitude `h` (m) lies in; below 0 and above 84,852 m,
/// the bottom and top layers.
fn layer_of(h: f64) -> usize {
    H_BASE[1..7].iter().position(|&hb| h < hb).unwrap_or(6)
}

/// [`exact_si`] with layer `i`'s formulas (at a boundary, both layers agree to rounding: the
/// standard is continuous).
fn exact_in_layer(h: f64, i: usize) -> [f64; 5] {
    let b = layer_bases();
    let t = b.t[i] + LAPSE[i] * (h - H_BASE[i]);
    let p = layer_pressure(b.p[i], b.t[i], LAPSE[i], h - H_BASE[i]);
    // Constant factors folded: one division for ρ, one square root for a.
    let a = (t * (GAMMA * R_STAR / M0)).sqrt();
    [t, p, p * (M0 / R_STAR) / t, a, 1.0 / a]
}

/// d/dh of [`exact_in_layer`]'s quantities, by layer `i`'s formulas (at a boundary, the
/// one-sided slope of that layer). Hydrostatics: dp/dh = −p·g₀M₀/(R*·T_M); ρ ∝ p/T_M;
/// a ∝ √T_M.
fn slopes_in_layer(h: f64, i: usize) -> [f64; 5] {
    let [t, p, rho, a, inverse_a] = exact_in_layer(h, i);
    let half_lapse_per_t = 0.5 * LAPSE[i] / t;
    [LAPSE[i], -p * GMR / t, -rho * (GMR + LAPSE[i]) / t, a * half_lapse_per_t, -inverse_a * half_lapse_per_t]
}

/// Converts SI to the public units and applies the molecular-weight ratio to T.
#[inline(always)]
fn air(z_m: f64, [t_molecular, p, rho, a, inverse_a]: [f64; 5]) -> Air {
    Air {
        temperature_k: t_molecular * molecular_weight_ratio(z_m),
        pressure_psf: p * PSF_PER_PA,
        density_slug_ft3: rho * SLUG_FT3_PER_KG_M3,
        sound_speed_fps: a * FT_PER_M,
        inverse_sound_speed_s_per_ft: inverse_a * M_PER_FT,
    }
}

/// Segment length of the atmosphere table, m of geopotential altitude. Every layer boundary
/// (USSA-1976 Table 4) is a multiple of it; the top segment, 84,800–84,900 m, holds the clamp
/// at 86 km geometric (84,852.05 m geopotential). A cubic Hermite segment on p ∝ exp(−h/H_s)
/// errs by about (step/H_s)⁴/384 relative (3e-10 at the smallest scale height, 5.6 km); the
/// measured worst over the whole range is 2.7e-10, in density near 32 km.
pub const TABLE_STEP_M: f64 = 100.0;

/// Power-basis cubics in t ∈ [0, 1] per segment, five quantities (T_M, p, ρ, a, 1/a) × four
/// coefficients, segment-major so that one evaluation reads one contiguous 160-byte block.
struct Table {
    /// Geopotential altitude (m) where the first segment starts.
    h0: f64,
    segments: Vec<[[f64; 4]; 5]>,
}

fn table() -> &'static Table {
    static TABLE: std::sync::OnceLock<Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(Table::build)
}

impl Table {
    fn build() -> Self {
        let h_lo = geopotential_m(MIN_ALTITUDE_FT * M_PER_FT);
        let h_hi = H_BASE[7];
        let first = (h_lo / TABLE_STEP_M).floor() as i64;
        let last = (h_hi / TABLE_STEP_M).ceil() as i64;
        let segments = (first..last)
            .map(|k| {
                let (a, b) = (k as f64 * TABLE_STEP_M, (k + 1) as f64 * TABLE_STEP_M);
                // The layer this segment lies in (its midpoint's), whose formulas give both ends.
                let layer = layer_of(0.5 * (a + b));
                let (ya, yb) = (exact_in_layer(a, layer), exact_in_layer(b, layer));
                let (ma, mb) = (slopes_in_layer(a, layer), slopes_in_layer(b, layer));
                let mut c = [[0.0; 4]; 5];
                for q in 0..5 {
                    let (y0, y1, d0, d1) = (ya[q], yb[q], ma[q] * TABLE_STEP_M, mb[q] * TABLE_STEP_M);
                    c[q] = [y0, d0, 3.0 * (y1 - y0) - 2.0 * d0 - d1, 2.0 * (y0 - y1) + d0 + d1];
                }
                c
            })
            .collect();
        Table { h0: first as f64 * TABLE_STEP_M, segments }
    }

    /// T_M, p, ρ, a, 1/a at geopotential altitude `h` (m), inside the table's range.
    #[inline(always)]
    fn at(&self, h: f64) -> [f64; 5] {
        // The segment by a binary search with branches rather than an index computed from h:
        // altitude moves little between evaluations, the branches are predicted, and the
        // coefficient loads start without waiting for h (see `interp::Grid`'s lookup).
        let (mut k, mut top) = (0, self.segments.len() - 1);
        while k < top {
            let mid = (k + top).div_ceil(2);
            if h >= self.h0 + mid as f64 * TABLE_STEP_M {
                k = mid;
            } else {
                top = mid - 1;
            }
        }
        let t = (h - (self.h0 + k as f64 * TABLE_STEP_M)) * (1.0 / TABLE_STEP_M);
        let c = &self.segments[k];
        // Estrin's scheme: two dependent multiply-adds deep instead of Horner's three.
        let t2 = t * t;
        [0, 1, 2, 3, 4].map(|q| (c[q][0] + t * c[q][1]) + t2 * (c[q][2] + t * c[q][3]))
    }
}

/// Whether an altitude lies inside the range this model represents.
pub fn in_range(altitude_ft: f64) -> bool {
    (MIN_ALTITUDE_FT..=MAX_ALTITUDE_FT).contains(&altitude_ft)
}

fn molecular_weight_ratio(z_m: f64) -> f64 {
    if z_m <= MW_RATIO_Z_M[0] {
        return 1.0;
    }
    // Linear between the standard's 500 m entries: its own recommended interpolation.
    let k = MW_RATIO_Z_M.windows(2).position(|w| z_m <= w[1]).unwrap_or(MW_RATIO_Z_M.len() - 2);
    let f = ((z_m - MW_RATIO_Z_M[k]) / (MW_RATIO_Z_M[k + 1] - MW_RATIO_Z_M[k])).clamp(0.0, 1.0);
    MW_RATIO[k] + f * (MW_RATIO[k + 1] - MW_RATIO[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{PSF_PER_PA, SLUG_FT3_PER_KG_M3};

    /// (geometric altitude m, T K, p Pa, ρ kg/m³, a m/s) from USSA-1976 Table I (geometric
    /// altitude). Layer boundaries appear at their geometric equivalents; the rest are in between.
    const TABLE: &[(f64, f64, f64, f64, f64)] = &[
        (0.0, 288.150, 1.013_25e5, 1.2250, 340.294),
        (5_000.0, 255.676, 5.404_8e4, 7.364_3e-1, 320.545),
        (10_000.0, 223.252, 2.650_0e4, 4.135_1e-1, 299.532),
        (11_019.0, 216.650, 2.263_2e4, 3.639_2e-1, 295.070),
        (15_000.0, 216.650, 1.211_1e4, 1.947_6e-1, 295.070),
        (20_063.0, 216.650, 5.474_9e3, 8.803_5e-2, 295.070),
        (25_000.0, 221.552, 2.549_2e3, 4.008_4e-2, 298.389),
        (30_000.0, 226.509, 1.197_0e3, 1.841_0e-2, 301.709),
        (32_162.0, 228.650, 8.680_2e2, 1.322_5e-2, 303.131),
        (40_000.0, 250.350, 2.871_4e2, 3.995_7e-3, 317.189),
        (47_350.0, 270.650, 1.109_1e2, 1.427_5e-3, 329.799),
        (50_000.0, 270.650, 7.977_9e1, 1.026_9e-3, 329.799),
        (60_000.0, 247.021, 2.195_8e1, 3.096_8e-4, 315.070),
        (70_000.0, 219.585, 5.220_9, 8.282_9e-5, 297.063),
        (80_000.0, 198.639, 1.052_4, 1.845_8e-5, 282.542),
        (86_000.0, 186.867, 3.733_8e-1, 6.958_0e-6, 274.096),
    ];

    #[test]
    fn matches_ussa1976_table_within_0_1_percent() {
        for &(z, t, p, rho, a) in TABLE {
            let air = at_altitude_ft(z * FT_PER_M);
            let rel = |got: f64, want: f64| ((got - want) / want).abs();
            assert!(rel(air.temperature_k, t) < 1e-3, "T at {z} m: {} vs {t}", air.temperature_k);
            assert!(rel(air.pressure_psf / PSF_PER_PA, p) < 1e-3, "p at {z} m: {} vs {p}", air.pressure_psf / PSF_PER_PA);
            assert!(rel(air.density_slug_ft3 / SLUG_FT3_PER_KG_M3, rho) < 1e-3, "rho at {z} m");
            assert!(rel(air.sound_speed_fps / FT_PER_M, a) < 1e-3, "a at {z} m");
        }
    }

    #[test]
    fn layers_are_continuous() {
        for &hb in &H_BASE[1..7] {
            let z = R0_M * hb / (R0_M - hb) * FT_PER_M;
            let below = at_altitude_ft(z - 1e-3);
            let above = at_altitude_ft(z + 1e-3);
            assert!((below.pressure_psf - above.pressure_psf).abs() / below.pressure_psf < 1e-6);
            assert!((below.temperature_k - above.temperature_k).abs() < 1e-4);
        }
    }

    /// The table against the formulas it is built from, at 200,001 altitudes across the whole
    /// range and at both sides of every layer boundary.
    #[test]
    fn table_agrees_with_the_formulas_to_1e_9() {
        let n = 200_000;
        let boundaries = H_BASE[1..7].iter().map(|&hb| R0_M * hb / (R0_M - hb) * FT_PER_M);
        let sweep = (0..=n).map(|i| MIN_ALTITUDE_FT + (MAX_ALTITUDE_FT - MIN_ALTITUDE_FT) * i as f64 / n as f64);
        let near_boundaries = boundaries.flat_map(|z| [-1.0, -1e-3, 0.0, 1e-3, 1.0].map(|d| z + d));
        let mut worst: f64 = 0.0;
        for z in sweep.chain(near_boundaries) {
            let (got, want) = (at_altitude_ft(z), exact_at_altitude_ft(z));
            for (g, w) in [
                (got.temperature_k, want.temperature_k),
                (got.pressure_psf, want.pressure_psf),
                (got.density_slug_ft3, want.density_slug_ft3),
                (got.sound_speed_fps, want.sound_speed_fps),
                (got.inverse_sound_speed_s_per_ft, want.inverse_sound_speed_s_per_ft),
                (got.inverse_sound_speed_s_per_ft * want.sound_speed_fps, 1.0),
            ] {
                worst = worst.max(((g - w) / w).abs());
            }
        }
        eprintln!("worst relative difference, table vs formulas: {worst:.1e}");
        assert!(worst < 1e-9, "{worst}");
    }

    /// The table's slope is the hydrostatic one (what linearization sees): dp/dz = −ρ g, with
    /// g = g₀ (r₀/(r₀+z))² since dH/dz = (r₀/(r₀+z))².
    #[test]
    fn table_slope_is_hydrostatic() {
        for z_m in [1_000.0, 10_999.0, 15_000.0, 18_288.0, 25_000.0, 40_000.0, 60_000.0, 80_000.0] {
            let (z, dz) = (z_m * FT_PER_M, 0.01);
            let dp_dz = (at_altitude_ft(z + dz).pressure_psf - at_altitude_ft(z - dz).pressure_psf) / (2.0 * dz);
            let g = crate::units::G0_FPS2 * (R0_M / (R0_M + z_m)).powi(2);
            let want = -at_altitude_ft(z).density_slug_ft3 * g;
            assert!((dp_dz / want - 1.0).abs() < 1e-6, "z {z_m} m: {dp_dz} vs {want}");
        }
    }

    #[test]
    fn clamps_outside_range() {
        let top = at_altitude_ft(MAX_ALTITUDE_FT);
        assert_eq!(at_altitude_ft(1e9), top);
        assert!(!in_range(1e9));
        assert!(at_altitude_ft(f64::MAX).pressure_psf.is_finite());
    }
}
