//! The trimmed drag polar of TN D-3343, CD(M, CL), and the lift solve's view of it at one Mach
//! number.

use super::curves::{combine, Hermite, SetBuilder};
use super::data;
use crate::interp::slopes;

/// The trimmed drag polar, CD(M, CL) over TN D-3343's grid: bicubic Hermite patches with PCHIP
/// node slopes along each direction and zero twist (C¹; along every grid line exactly the 1-D
/// PCHIP of that line). Grouped by CL node j the surface is Σ_j [H_j(CL)·F_j(M) + H̃_j(CL)·G_j(M)]
/// with F_j the CD along node j (a Mach curve with PCHIP slopes) and G_j its CL slope (a Mach
/// curve with zero Mach slopes, which is what zero twist means). At one Mach number the polar is
/// then a cubic in CL per CL segment, and each of that cubic's power-basis coefficients is a
/// fixed linear combination of the F_j and G_j — so it is itself a Mach curve on the same grid
/// (the combination of the Hermite data), held in the shared curve set. The lift solve, a
/// serial chain of Newton steps, then reads a segment's four coefficients and evaluates the
/// cubic and its slope: no conversion from Hermite data on the chain.
pub(super) struct Drag {
    /// CL nodes, evenly spaced (TN D-3343: 0 to 0.6 by 0.1).
    pub(super) cl: &'static [f64],
    /// First of the polar's curves: segment j's coefficients c0..c3 of
    /// CD = c0 + c1·u + c2·u² + c3·u³ (u = |CL| − CL_j) are curves `coefficients + 4j ..+4`;
    /// the last "segment", beyond the measured CL, is the report's parabola.
    pub(super) coefficients: usize,
    pub(super) cl_max: f64,
}

/// The polar at one Mach number: the set's values there.
pub(super) struct PolarAtMach<'a> {
    drag: &'a Drag,
    at_mach: &'a [f64],
}

impl Drag {
    /// Cells beyond a row's measured CL are filled with the report's drag-due-to-lift rule
    /// CD = CD(CL_max) + K·(CL² − CL_max²) before the surface is built.
    pub(super) fn add_to(set: &mut SetBuilder, t: &'static data::DragPolar) -> Self {
        let rows: Vec<Vec<f64>> =
            t.cd.iter()
                .zip(t.k)
                .map(|(row, &k)| {
                    let last = row.iter().rposition(|v| v.is_finite()).expect("a drag row with data");
                    let (cl_max, cd_max) = (t.cl[last], row[last]);
                    row.iter().zip(t.cl).map(|(&cd, &cl)| if cd.is_finite() { cd } else { cd_max + k * (cl * cl - cl_max * cl_max) }).collect()
                })
                .collect();
        // CL slopes: PCHIP inside, with the two ends set by what the polar is beyond them — zero at
        // CL = 0 (the polar is even in CL, so a nonzero slope there would put a kink at zero lift)
        // and 2·K·CL_max at the last column, where the report's parabola takes over (C¹ there).
        let cl_slopes: Vec<Vec<f64>> = rows
            .iter()
            .zip(t.k)
            .map(|(r, &k)| {
                let mut d = vec![0.0; r.len()];
                slopes(t.cl, r, &mut d);
                d[0] = 0.0;
                d[r.len() - 1] = 2.0 * k * t.cl[t.cl.len() - 1];
                d
            })
            .collect();
        let step = t.cl[1] - t.cl[0];
        assert!(t.cl[0] == 0.0 && t.cl.windows(2).all(|w| ((w[1] - w[0]) - step).abs() < 1e-12), "{}: the polar's CL nodes must be evenly spaced from 0", t.source);
        let pchip = |y: Vec<f64>| {
            let mut m = vec![0.0; y.len()];
            slopes(t.mach, &y, &mut m);
            (y, m)
        };
        let column = |m: &Vec<Vec<f64>>, j: usize| m.iter().map(|r| r[j]).collect::<Vec<f64>>();
        let f: Vec<Hermite> = (0..t.cl.len()).map(|j| pchip(column(&rows, j))).collect();
        let g: Vec<Hermite> = (0..t.cl.len()).map(|j| (column(&cl_slopes, j), vec![0.0; t.mach.len()])).collect();
        let k = pchip(t.k.to_vec());
        let zero = (vec![0.0; t.mach.len()], vec![0.0; t.mach.len()]);
        let (inv_h, cl_max) = (1.0 / step, t.cl[t.cl.len() - 1]);
        let mut segments: Vec<[Hermite; 4]> = (0..t.cl.len() - 1)
            .map(|j| {
                // Hermite data (F_j, G_j, F_j+1, G_j+1) over the step h to c0 + c1·u + c2·u² + c3·u³.
                let (f0, g0, f1, g1) = (&f[j], &g[j], &f[j + 1], &g[j + 1]);
                [
                    f0.clone(),
                    g0.clone(),
                    combine(&[(-3.0 * inv_h * inv_h, f0), (3.0 * inv_h * inv_h, f1), (-2.0 * inv_h, g0), (-inv_h, g1)]),
                    combine(&[(2.0 * inv_h.powi(3), f0), (-2.0 * inv_h.powi(3), f1), (inv_h * inv_h, g0), (inv_h * inv_h, g1)]),
                ]
            })
            .collect();
        // Beyond the last node: CD = CD_edge + K·(CL² − CL_max²), in u = |CL| − CL_max.
        segments.push([f[t.cl.len() - 1].clone(), combine(&[(2.0 * cl_max, &k)]), k, zero]);
        let coefficients = set.curves.len();
        for (y, m) in segments.into_iter().flatten() {
            set.curve_with_slopes(t.mach, y, m);
        }
        Self { cl: t.cl, coefficients, cl_max }
    }

    /// The polar at the Mach number whose curve-set values are `at_mach`.
    pub(super) fn at<'a>(&'a self, at_mach: &'a [f64]) -> PolarAtMach<'a> {
        PolarAtMach { drag: self, at_mach }
    }
}

impl PolarAtMach<'_> {
    /// CD at zero lift.
    pub(super) fn zero_lift(&self) -> f64 {
        self.at_mach[self.drag.coefficients]
    }

    /// The report's drag-due-to-lift factor K = ΔCD/ΔCL² (c2 of the parabola beyond the data).
    pub(super) fn k(&self) -> f64 {
        self.at_mach[self.drag.coefficients + 4 * (self.drag.cl.len() - 1) + 2]
    }

    /// CD and dCD/dCL at a lift coefficient; the polar is taken symmetric in CL, and beyond the
    /// measured CL it follows the report's K. Also says whether CL was inside the measured range.
    #[inline(always)]
    pub(super) fn cd(&self, cl: f64) -> (f64, f64, bool) {
        let d = self.drag;
        let a = cl.abs();
        // The segment by comparisons, not by converting a·(1/step) to an index: the branches
        // are predicted (CL moves little between evaluations), so the coefficient loads need
        // not wait for CL — only u does. A computed index would put a conversion and a load
        // on the solve's serial chain in each Newton step.
        let mut j = 0;
        while j + 1 < d.cl.len() && a >= d.cl[j + 1] {
            j += 1;
        }
        let u = a - d.cl[j];
        let c = &self.at_mach[d.coefficients + 4 * j..d.coefficients + 4 * j + 4];
        // Estrin's scheme (a shorter chain than Horner's in a serial solve).
        let u2 = u * u;
        let cd = (c[0] + u * c[1]) + u2 * (c[2] + u * c[3]);
        let slope = (c[1] + u * (2.0 * c[2])) + u2 * (3.0 * c[3]);
        (cd, cl.signum() * slope, a <= d.cl_max)
    }
}
