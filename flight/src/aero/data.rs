//! The X-15's aerodynamic data, transcribed from the NASA reports.
//!
//! Each table names the report and figure it was read from. Values are as tabulated in the
//! project's data sheet (read by eye from the scans, ±5–10 %). Static and control derivatives are
//! per **degree**, rate derivatives per **radian** of the non-dimensional rate (p b/2V, q c̄/2V,
//! r b/2V), exactly as the reports give them; [`super`] converts to radians once.
//! TN D-2532 defines δa as the *total* differential deflection δhL − δhR (its symbols list),
//! while this model's aileron is the paper's half difference (δL − δR)/2; [`super`] doubles the
//! per-degree aileron derivatives accordingly ([`AILERON_TOTAL_PER_HALF`]). δv is the average of
//! the upper and lower rudders, as this model's δr.
//! `NAN` marks a band/Mach cell the figure does not cover; such a band is interpolated over the
//! Mach numbers it does have and held constant beyond them.
//!
//! Sources:
//! - \[Y64\] NASA TN D-2532, Yancey 1964, flight-measured derivatives, CG 20 % MAC.
//! - \[W62\] NASA TM X-714, Walker & Wolowicz 1962.
//! - \[S66\] NASA TN D-3343, Saltzman & Garringer 1966, trimmed lift and drag, power off.
//! - \[W60\] NASA TM X-287, Walker & Wolowicz 1960, theory (rates the flights did not measure).
//! - \[HJ72\] NASA CR-2144, Heffley & Jewell 1972, one complete linear point (M 2, 60,000 ft).

const NAN: f64 = f64::NAN;

/// A derivative tabulated against Mach in angle-of-attack bands.
pub struct BandTable {
    /// What the table holds, with its unit.
    pub name: &'static str,
    /// Report and figure.
    pub source: &'static str,
    /// Centre of each α band, degrees.
    pub alpha_deg: &'static [f64],
    /// Mach breakpoints shared by all bands.
    pub mach: &'static [f64],
    /// One row per band; `NAN` where the band has no datum.
    pub values: &'static [&'static [f64]],
}

/// A quantity tabulated against Mach only.
pub struct MachTable {
    pub name: &'static str,
    pub source: &'static str,
    pub mach: &'static [f64],
    pub values: &'static [f64],
}

const MACH_Y64_LON: &[f64] = &[0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0];
const MACH_Y64_LAT: &[f64] = &[0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0];
const MACH_W60: &[f64] = &[2.0, 3.0, 4.0, 5.0, 6.0, 8.0];

// ---- Longitudinal [Y64 Figs. 14, 15, 17, 18] ------------------------------------------------

pub const CN_ALPHA: BandTable = BandTable {
    name: "CNα, normal-force-curve slope, 1/deg",
    source: "NASA TN D-2532 fig. 14 (α bands −2.7–8°, 8–16°)",
    alpha_deg: &[4.0, 12.0],
    mach: MACH_Y64_LON,
    values: &[&[0.0667, 0.0707, 0.0803, 0.0787, 0.0712, 0.0600, 0.0510, 0.0441, 0.0348, 0.0310, 0.0300], &[0.0652, 0.0744, 0.0870, 0.0852, 0.0752, 0.0632, 0.0558, 0.0509, 0.0442, 0.0402, 0.0379]],
};

pub const CM_ALPHA: BandTable = BandTable {
    name: "Cmα, static longitudinal stability, 1/deg",
    source: "NASA TN D-2532 fig. 15",
    alpha_deg: &[4.0, 9.0, 13.0],
    mach: MACH_Y64_LON,
    values: &[
        &[-0.015, -0.020, -0.023, -0.028, -0.029, -0.027, -0.020, -0.016, -0.011, -0.008, -0.006],
        &[NAN, NAN, -0.025, -0.033, -0.030, -0.027, -0.021, -0.016, -0.009, -0.007, -0.005],
        &[NAN, NAN, -0.040, -0.038, -0.036, -0.028, -0.021, -0.015, -0.007, -0.008, -0.008],
    ],
};

pub const CM_DELTA_H: BandTable = BandTable {
    name: "Cmδh, stabilizer pitch effectiveness, 1/deg",
    source: "NASA TN D-2532 fig. 18",
    alpha_deg: &[4.0, 14.0],
    mach: MACH_Y64_LON,
    values: &[&[-0.026, -0.027, -0.028, -0.024, -0.018, -0.012, -0.010, -0.009, -0.0075, -0.006, -0.0055], &[NAN, -0.028, -0.029, -0.025, -0.019, -0.014, -0.012, -0.011, -0.010, -0.010, -0.009]],
};

pub const CM_Q: MachTable =
    MachTable { name: "Cmq + Cmα̇, pitch damping, 1/rad", source: "NASA TN D-2532 fig. 17", mach: MACH_Y64_LON, values: &[-11.0, -13.0, -20.0, -14.0, -9.0, -6.5, -5.5, -5.0, -4.6, -4.5, -4.3] };

/// Trim angle of attack at fixed stabilizer, the calibration target for Cm0(M).
/// Rows: δh = −10°, −20°, −35°; columns: `mach`.
pub struct TrimCurves {
    pub source: &'static str,
    pub mach: &'static [f64],
    pub delta_h_deg: &'static [f64],
    pub alpha_deg: &'static [&'static [f64]],
}

/// The curves are wind-tunnel predictions (the figure's flight points agree with them); the
/// figure states no CG, q̄ or power condition. Values re-read from the scan against the axis
/// ticks (±0.3°); they differ from the data sheet's section 5.6 by up to 1.2°.
pub const TRIM_ALPHA_W62: TrimCurves = TrimCurves {
    source: "NASA TM X-714 fig. 8 (trim capability: α_trim vs M for fixed stabilizer)",
    mach: &[1.2, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0],
    delta_h_deg: &[-10.0, -20.0, -35.0],
    alpha_deg: &[&[10.5, 7.7, 5.6, 5.1, 5.9, 7.3, 8.9], &[17.6, 13.8, 11.2, 10.3, 14.8, 18.7, 20.5], &[20.5, 19.2, 16.7, 19.1, 26.1, 30.1, 31.7]],
};

// ---- Lift and drag [S66 figs. 8–10] ---------------------------------------------------------

/// Trimmed drag coefficient vs (Mach, lift coefficient), power off, base drag included.
pub struct DragPolar {
    pub source: &'static str,
    pub mach: &'static [f64],
    pub cl: &'static [f64],
    /// One row per Mach number; `NAN` beyond the measured lift range.
    pub cd: &'static [&'static [f64]],
    /// Drag-due-to-lift factor K = ΔCD/ΔCL², used beyond the last measured CL.
    pub k: &'static [f64],
}

pub const DRAG: DragPolar = DragPolar {
    source: "NASA TN D-3343 figs. 8–10",
    mach: &[0.6, 0.9, 1.1, 1.4, 2.0, 3.0, 4.0, 5.0, 5.8],
    cl: &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    cd: &[
        &[0.066, 0.070, 0.077, 0.085, 0.100, 0.120, NAN],
        &[0.070, 0.073, 0.080, 0.090, 0.105, 0.130, 0.160],
        &[0.120, 0.125, 0.130, 0.145, 0.160, 0.190, 0.215],
        &[0.100, 0.105, 0.115, 0.132, 0.155, 0.190, 0.225],
        &[0.082, 0.085, 0.095, 0.120, 0.158, 0.205, 0.255],
        &[0.060, 0.068, 0.090, 0.125, 0.180, 0.245, 0.320],
        &[0.045, 0.055, 0.089, 0.130, 0.195, 0.275, 0.370],
        &[0.037, 0.050, 0.087, 0.133, 0.200, 0.287, 0.385],
        &[0.033, 0.046, 0.085, 0.135, 0.203, 0.290, NAN],
    ],
    k: &[0.29, 0.26, 0.25, 0.33, 0.56, 0.80, 0.95, 1.05, 1.12],
};

/// Drag increment of the four speed brakes fully open (35°), vs Mach; the model scales it
/// linearly with the opening. Lift and moments of the brakes are not published.
pub const SPEED_BRAKE_CD: MachTable =
    MachTable { name: "ΔCD, speed brakes at 35°", source: "NASA TN D-3343 fig. 19", mach: &[1.1, 1.4, 2.0, 3.0, 4.0, 5.0, 5.8], values: &[0.12, 0.10, 0.082, 0.065, 0.058, 0.055, 0.054] };

// ---- Lateral-directional [Y64 figs. 19–25], lower rudder on ---------------------------------

pub const CN_BETA: BandTable = BandTable {
    name: "Cnβ, directional stability, 1/deg",
    source: "NASA TN D-2532 fig. 19 (lower rudder on)",
    alpha_deg: &[4.0, 12.0, 20.0],
    mach: MACH_Y64_LAT,
    values: &[
        &[0.0080, 0.0095, 0.0100, 0.0085, 0.0065, 0.0045, 0.0038, 0.0032, 0.0027],
        &[NAN, 0.0060, 0.0080, 0.0075, 0.0065, 0.0055, 0.0045, 0.0040, NAN],
        &[0.0000, 0.0040, 0.0000, 0.0015, 0.0040, 0.0065, 0.0070, 0.0070, NAN],
    ],
};

pub const CL_BETA: BandTable = BandTable {
    name: "Clβ, effective dihedral, 1/deg",
    source: "NASA TN D-2532 fig. 20",
    alpha_deg: &[4.0, 12.0, 20.0],
    mach: MACH_Y64_LAT,
    values: &[
        &[-0.0002, -0.0004, -0.0004, -0.0004, -0.0001, 0.0005, 0.0002, 0.0001, 0.0000],
        &[NAN, -0.0010, -0.0018, -0.0012, -0.0005, 0.0005, 0.0004, 0.0003, NAN],
        &[-0.0003, -0.0020, -0.0016, -0.0010, -0.0004, 0.0000, 0.0002, 0.0003, NAN],
    ],
};

pub const CY_BETA: BandTable = BandTable {
    name: "CYβ, side force due to sideslip, 1/deg",
    source: "NASA TN D-2532 fig. 21",
    alpha_deg: &[4.0, 12.0, 20.0],
    mach: MACH_Y64_LAT,
    values: &[
        &[-0.027, -0.033, -0.030, -0.027, -0.025, -0.022, -0.020, -0.019, -0.018],
        &[NAN, -0.028, -0.028, -0.027, -0.026, -0.025, -0.023, -0.021, NAN],
        &[-0.018, -0.025, -0.018, -0.020, -0.024, -0.030, -0.030, -0.026, NAN],
    ],
};

pub const CN_R: MachTable =
    MachTable { name: "Cnr − Cnβ̇, yaw damping, 1/rad (α 0–16°)", source: "NASA TN D-2532 fig. 22", mach: MACH_Y64_LAT, values: &[-1.2, -1.7, -1.95, -1.8, -1.6, -1.5, -1.2, -1.05, -0.95] };

pub const CN_DELTA_V: MachTable = MachTable {
    name: "Cnδv, rudder yaw effectiveness, 1/deg (α ≈ 4°)",
    source: "NASA TN D-2532 fig. 23",
    mach: MACH_Y64_LAT,
    values: &[-0.0045, -0.0055, -0.0062, -0.0057, -0.0050, -0.0040, -0.0033, -0.0027, -0.0025],
};

pub const CL_DELTA_V: MachTable =
    MachTable {
        name: "Clδv, rudder roll effectiveness, 1/deg (α ≈ 4°)", source: "NASA TN D-2532 fig. 23", mach: MACH_Y64_LAT, values: &[0.0001, 0.0001, 0.0002, 0.0004, 0.0002, 0.0, 0.0, 0.0, 0.0]
    };

pub const CN_DELTA_A: MachTable = MachTable {
    name: "Cnδa, yaw due to differential stabilizer, 1/deg (α ≈ 8°)",
    source: "NASA TN D-2532 fig. 24",
    mach: MACH_Y64_LAT,
    values: &[0.0011, 0.0012, 0.0012, 0.0011, 0.0009, 0.0007, 0.0006, 0.0005, 0.0005],
};

pub const CL_DELTA_A: MachTable = MachTable {
    name: "Clδa, roll due to differential stabilizer, 1/deg (α ≈ 8°)",
    source: "NASA TN D-2532 fig. 25",
    mach: MACH_Y64_LAT,
    values: &[0.0013, 0.0015, 0.0015, 0.0014, 0.0010, 0.0007, 0.0006, 0.0005, 0.0005],
};

// ---- Theory for the rates the flights did not measure [W60] ---------------------------------

pub const CL_P: MachTable = MachTable {
    name: "Clp, roll damping, 1/rad (α = 0)",
    source: "NASA TM X-287 (theory), via the data sheet's section 5.5",
    mach: MACH_W60,
    values: &[-0.290, -0.207, -0.160, -0.128, -0.107, -0.077],
};

pub const CN_P: MachTable =
    MachTable { name: "Cnp, yaw due to roll rate, 1/rad (α = 8°)", source: "NASA TM X-287 (theory)", mach: MACH_W60, values: &[-0.071, -0.048, -0.040, -0.036, -0.035, -0.036] };

pub const CL_R: MachTable =
    MachTable { name: "Clr, roll due to yaw rate, 1/rad (α = 8°)", source: "NASA TM X-287 (theory)", mach: MACH_W60, values: &[-0.046, -0.055, -0.071, -0.085, -0.096, -0.115] };

pub const CY_R: MachTable =
    MachTable { name: "CYr, side force due to yaw rate, 1/rad (α = 8°)", source: "NASA TM X-287 (theory)", mach: MACH_W60, values: &[-0.85, -1.34, -1.49, -1.52, -1.52, -1.46] };

// ---- Single-point values [HJ72] ------------------------------------------------------------

/// TN D-2532's total differential δhL − δhR per unit of the paper's half difference.
pub const AILERON_TOTAL_PER_HALF: f64 = 2.0;

/// CY due to total differential stabilizer, 1/rad, NASA CR-2144 at M 2 (held at every Mach: it is
/// small and no Mach trend is published).
pub const CY_DELTA_A_PER_RAD: f64 = -0.055;

/// Stabilizer arm, as a multiple of c̄: Cmδe/CLδe = −0.900/0.509 from NASA CR-2144 at M 2.
/// Used to derive CNδh(M, α) = −Cmδh(M, α)/arm from the flight-measured Cmδh, because no
/// flight-measured CNδh vs Mach is published.
pub const STABILIZER_ARM_CBAR: f64 = 0.900 / 0.509;

/// Vertical-tail arm, as a multiple of b: −Cnδr/CYδr = 0.298/0.470 from NASA CR-2144 at M 2.
/// Used to derive CYδv(M) = −Cnδv(M)/arm from the flight-measured Cnδv.
pub const RUDDER_ARM_SPAN: f64 = 0.298 / 0.470;
