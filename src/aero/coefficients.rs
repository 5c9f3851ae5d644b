//! The table-driven aerodynamic coefficient build-up.
//!
//! Each of the six coefficients is a sum of terms; a term is a constant or a gridded
//! table over some [`AeroVar`]s, multiplied by up to [`MAX_FACTORS`] further variables:
//!
//! ```text
//! C_L = C_L(alpha, flap) + C_Lq · q̂ + C_Lδe(alpha) · δe + C_Lα̇ · α̇̂
//! ```
//!
//! This is the classic build-up of JSBSim's `<aerodynamics>` axes and of the paper's
//! look-up tables, with the variable of every input and factor resolved when the model
//! is loaded: evaluating allocates nothing and looks up no names.

use crate::tables::{Breakpoints, GriddedTable, MAX_DIMS};
use crate::units::Dimension;
use std::sync::Arc;

/// Most factors a term may multiply its value by.
pub const MAX_FACTORS: usize = 3;

/// A variable the aerodynamic tables can depend on (SI units; `*_hat` are the usual
/// non-dimensional rates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum AeroVar {
    /// Angle of attack, rad.
    Alpha,
    /// Sideslip, rad.
    Beta,
    /// |sideslip|, rad (for symmetric effects such as drag due to sideslip).
    AbsBeta,
    /// Mach number.
    Mach,
    /// True airspeed, m/s.
    Tas,
    /// Dynamic pressure, Pa.
    Qbar,
    /// Geometric altitude above mean sea level, m.
    AltMsl,
    /// Height of the reference point above the ground, divided by the span (ground effect).
    HeightAglOverSpan,
    /// Body roll rate relative to the air mass, rad/s.
    P,
    /// Body pitch rate relative to the air mass, rad/s.
    Q,
    /// Body yaw rate relative to the air mass, rad/s.
    R,
    /// Roll rate relative to the air, `p b / 2V`.
    PHat,
    /// Pitch rate relative to the air, `q c / 2V`.
    QHat,
    /// Yaw rate relative to the air, `r b / 2V`.
    RHat,
    /// `α̇ c / 2V`.
    AlphaDotHat,
    /// `β̇ b / 2V`.
    BetaDotHat,
    /// Elevator or stabilator deflection, rad (positive trailing edge down).
    Elevator,
    /// Aileron deflection, rad (positive right aileron trailing edge down / roll left).
    Aileron,
    /// Rudder deflection, rad (positive trailing edge left / nose left).
    Rudder,
    /// Flap deflection, rad.
    Flap,
    /// Pitch trim (trim tab or stabilator trim) deflection, rad.
    PitchTrim,
    /// Landing gear extension, 0 (up) to 1 (down).
    Gear,
}

impl AeroVar {
    /// Number of variables.
    pub const COUNT: usize = 22;

    /// All variables, in index order.
    pub const ALL: [AeroVar; Self::COUNT] = [
        AeroVar::Alpha,
        AeroVar::Beta,
        AeroVar::AbsBeta,
        AeroVar::Mach,
        AeroVar::Tas,
        AeroVar::Qbar,
        AeroVar::AltMsl,
        AeroVar::HeightAglOverSpan,
        AeroVar::P,
        AeroVar::Q,
        AeroVar::R,
        AeroVar::PHat,
        AeroVar::QHat,
        AeroVar::RHat,
        AeroVar::AlphaDotHat,
        AeroVar::BetaDotHat,
        AeroVar::Elevator,
        AeroVar::Aileron,
        AeroVar::Rudder,
        AeroVar::Flap,
        AeroVar::PitchTrim,
        AeroVar::Gear,
    ];

    /// The name used in vehicle files.
    pub fn name(self) -> &'static str {
        match self {
            AeroVar::Alpha => "alpha",
            AeroVar::Beta => "beta",
            AeroVar::AbsBeta => "abs_beta",
            AeroVar::Mach => "mach",
            AeroVar::Tas => "tas",
            AeroVar::Qbar => "qbar",
            AeroVar::AltMsl => "alt_msl",
            AeroVar::HeightAglOverSpan => "h_agl_over_span",
            AeroVar::P => "p",
            AeroVar::Q => "q",
            AeroVar::R => "r",
            AeroVar::PHat => "p_hat",
            AeroVar::QHat => "q_hat",
            AeroVar::RHat => "r_hat",
            AeroVar::AlphaDotHat => "alpha_dot_hat",
            AeroVar::BetaDotHat => "beta_dot_hat",
            AeroVar::Elevator => "elevator",
            AeroVar::Aileron => "aileron",
            AeroVar::Rudder => "rudder",
            AeroVar::Flap => "flap",
            AeroVar::PitchTrim => "pitch_trim",
            AeroVar::Gear => "gear",
        }
    }

    /// The variable of a vehicle-file name.
    pub fn from_name(name: &str) -> Option<AeroVar> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }

    /// The physical dimension of the variable (breakpoints must be given in a unit of it).
    pub fn dimension(self) -> Dimension {
        match self {
            AeroVar::Alpha
            | AeroVar::Beta
            | AeroVar::AbsBeta
            | AeroVar::Elevator
            | AeroVar::Aileron
            | AeroVar::Rudder
            | AeroVar::Flap
            | AeroVar::PitchTrim => Dimension::Angle,
            AeroVar::Tas => Dimension::Speed,
            AeroVar::P | AeroVar::Q | AeroVar::R => Dimension::AngularRate,
            AeroVar::Qbar => Dimension::Pressure,
            AeroVar::AltMsl => Dimension::Length,
            AeroVar::Mach
            | AeroVar::HeightAglOverSpan
            | AeroVar::PHat
            | AeroVar::QHat
            | AeroVar::RHat
            | AeroVar::AlphaDotHat
            | AeroVar::BetaDotHat
            | AeroVar::Gear => Dimension::None,
        }
    }
}

/// The values of every [`AeroVar`] at one evaluation, indexed by the variable (all 0
/// by default). One slot more, always 1.0, stands for a term's missing factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroVars([f64; AeroVar::COUNT + 1]);

impl Default for AeroVars {
    fn default() -> Self {
        let mut v = [0.0; AeroVar::COUNT + 1];
        v[ONE as usize] = 1.0;
        Self(v)
    }
}

impl AeroVars {
    /// The values, in [`AeroVar::ALL`] order.
    pub fn values(&self) -> &[f64] {
        &self.0[..AeroVar::COUNT]
    }

    /// The value of a variable.
    #[inline]
    pub fn get(&self, v: AeroVar) -> f64 {
        self.0[v as usize]
    }

    /// Sets a variable.
    #[inline]
    pub fn set(&mut self, v: AeroVar, x: f64) {
        self.0[v as usize] = x;
    }
}

/// The axes of the three force coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceAxes {
    /// `C_D, C_Y, C_L`: drag (opposite the air-relative velocity), side force (wind y),
    /// lift (wind -z).
    Wind,
    /// `C_X, C_Y, C_Z` along the body axes.
    Body,
}

/// Index of a coefficient in [`AeroCoefficients`]: forces 0..3, moments 3..6.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum Coefficient {
    /// `C_D` (wind axes) or `C_X` (body axes).
    Force0,
    /// `C_Y`.
    Force1,
    /// `C_L` (wind axes) or `C_Z` (body axes).
    Force2,
    /// Rolling moment `C_l`, body axes, about the moment reference point.
    Cl,
    /// Pitching moment `C_m`.
    Cm,
    /// Yawing moment `C_n`.
    Cn,
}

impl Coefficient {
    /// The coefficient of a vehicle-file name, given the force axes in use.
    pub fn from_name(name: &str, axes: ForceAxes) -> Option<Coefficient> {
        Some(match (name, axes) {
            ("CD", ForceAxes::Wind) | ("CX", ForceAxes::Body) => Coefficient::Force0,
            ("CY", _) => Coefficient::Force1,
            ("CL", ForceAxes::Wind) | ("CZ", ForceAxes::Body) => Coefficient::Force2,
            ("Cl", _) => Coefficient::Cl,
            ("Cm", _) => Coefficient::Cm,
            ("Cn", _) => Coefficient::Cn,
            _ => return None,
        })
    }

    /// The names accepted for the given force axes.
    pub fn names(axes: ForceAxes) -> &'static str {
        match axes {
            ForceAxes::Wind => "CD, CY, CL, Cl, Cm, Cn",
            ForceAxes::Body => "CX, CY, CZ, Cl, Cm, Cn",
        }
    }
}

/// The six coefficients of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AeroCoefficients {
    /// Force coefficients in the model's [`ForceAxes`].
    pub force: [f64; 3],
    /// `C_l, C_m, C_n` about the moment reference point, body axes.
    pub moment: [f64; 3],
}

/// Where a term's value comes from.
// Terms are built once per model and read through their plan (`Planned`) when evaluated:
// boxing the table would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum TermValue {
    /// A constant.
    Constant(f64),
    /// A gridded table over the given variables (one per table axis, in axis order).
    Table {
        /// The table, already scaled to per-SI units.
        table: GriddedTable,
        /// The variable feeding each axis.
        inputs: [AeroVar; MAX_DIMS],
    },
}

/// One term of a coefficient: `value × factor₁ × factor₂ …`.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// The coefficient this term adds to.
    pub coefficient: Coefficient,
    /// The value (constant or table).
    pub value: TermValue,
    /// Multiplying variables (`None` = unused slot).
    pub factors: [Option<AeroVar>; MAX_FACTORS],
    /// A label for diagnostics (the term's name in the vehicle file).
    pub label: String,
}

impl Term {
    /// The term's contribution at `vars`.
    #[inline]
    pub fn evaluate(&self, vars: &AeroVars) -> f64 {
        let mut v = match &self.value {
            TermValue::Constant(c) => *c,
            TermValue::Table { table, inputs } => {
                let n = table.dims();
                let mut x = [0.0; MAX_DIMS];
                for k in 0..n {
                    x[k] = vars.get(inputs[k]);
                }
                table.lookup(&x[..n])
            }
        };
        for f in self.factors.iter().flatten() {
            v *= vars.get(*f);
        }
        v
    }
}

/// Most distinct (variable, breakpoint set) pairs a model locates once per evaluation.
const MAX_LOCATORS: usize = 48;

/// Where each breakpoint search of a [`TableAero`] ended last time
/// ([`Breakpoints::locate_hinted`]): a vehicle's working memory, which makes the next
/// evaluation's searches cheap and never changes their result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LocateHints([u32; MAX_LOCATORS]);

impl Default for LocateHints {
    fn default() -> Self {
        Self([0; MAX_LOCATORS])
    }
}

/// A table-driven aerodynamic model: the sum of its terms.
///
/// Built with [`TableAero::new`], which plans the evaluation: every distinct pair of
/// input variable and breakpoint set is *located* once per evaluation, and each table
/// then interpolates in the located cells (a model of 30 tables over a few shared
/// breakpoint sets needs a handful of searches instead of one per table axis).
#[derive(Debug, Clone, PartialEq)]
pub struct TableAero {
    /// Axes of the force coefficients.
    pub force_axes: ForceAxes,
    /// The terms, in file order.
    terms: Vec<Term>,
    /// Distinct (variable, breakpoints) pairs to locate.
    locators: Vec<(AeroVar, Arc<Breakpoints>)>,
    /// Per term, what its evaluation reads, in one place.
    planned: Vec<Planned>,
}

/// A term as [`TableAero::evaluate`] works it: its shape with the table's data, the
/// locators of its axes and the steps between cell corners resolved when the model is
/// built, so an evaluation follows no pointers and tests no lengths.
#[derive(Debug, Clone, PartialEq)]
struct Planned {
    shape: Shape,
    coefficient: Coefficient,
    /// The factors' variables, [`ONE`] where there is none.
    factors: [u8; MAX_FACTORS],
}

/// Index of a slot that holds 1.0 after the variables (a missing factor).
const ONE: u8 = AeroVar::COUNT as u8;

/// A planned term's value: the interpolations of [`GriddedTable`] for one, two and three
/// axes, through the same functions (`tables::cell1` to `cell3`, so the same numbers).
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    Constant(f64),
    /// One axis: its locator.
    T1 {
        data: Arc<[f64]>,
        ax: u8,
    },
    /// Two axes: locators, the first axis's stride and the corner steps.
    T2 {
        data: Arc<[f64]>,
        ax: [u8; 2],
        sx: usize,
        steps: [usize; 2],
    },
    /// Three axes: locators, the first two axes' strides and the corner steps.
    T3 {
        data: Arc<[f64]>,
        ax: [u8; 3],
        strides: [usize; 2],
        steps: [usize; 3],
    },
    /// More axes: the term's table interpolates (term index, locators).
    General {
        term: usize,
        ax: [u8; MAX_DIMS],
    },
}

impl TableAero {
    /// A model of these terms, with its evaluation planned (see the type docs).
    pub fn new(force_axes: ForceAxes, terms: Vec<Term>) -> Self {
        let mut locators: Vec<(AeroVar, Arc<Breakpoints>)> = Vec::new();
        let mut planned = Vec::with_capacity(terms.len());
        for (ti, t) in terms.iter().enumerate() {
            let mut axes = [0u8; MAX_DIMS];
            if let TermValue::Table { table, inputs } = &t.value {
                for k in 0..table.dims() {
                    let bp = &table.axes()[k];
                    let idx = match locators
                        .iter()
                        .position(|(v, b)| *v == inputs[k] && Arc::ptr_eq(b, bp))
                    {
                        Some(i) => i,
                        None => {
                            locators.push((inputs[k], bp.clone()));
                            locators.len() - 1
                        }
                    };
                    axes[k] = idx.min(u8::MAX as usize) as u8;
                }
            }
            let shape = match &t.value {
                TermValue::Constant(c) => Shape::Constant(*c),
                TermValue::Table { table, .. } => {
                    let data = table.shared_data();
                    let steps = table.corner_steps();
                    let strides = table.strides();
                    match table.dims() {
                        1 => Shape::T1 { data, ax: axes[0] },
                        2 => Shape::T2 {
                            data,
                            ax: [axes[0], axes[1]],
                            sx: strides[0],
                            steps: [steps[0], steps[1]],
                        },
                        3 => Shape::T3 {
                            data,
                            ax: [axes[0], axes[1], axes[2]],
                            strides: [strides[0], strides[1]],
                            steps: [steps[0], steps[1], steps[2]],
                        },
                        _ => Shape::General { term: ti, ax: axes },
                    }
                }
            };
            let mut factors = [ONE; MAX_FACTORS];
            for (slot, f) in factors.iter_mut().zip(t.factors.iter().flatten()) {
                *slot = *f as u8;
            }
            planned.push(Planned {
                shape,
                coefficient: t.coefficient,
                factors,
            });
        }
        Self {
            force_axes,
            terms,
            locators,
            planned,
        }
    }

    /// The terms, in file order.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// The coefficients at `vars`. Allocates nothing.
    #[inline]
    pub fn evaluate(&self, vars: &AeroVars) -> AeroCoefficients {
        self.evaluate_hinted(vars, &mut LocateHints::default())
    }

    /// [`Self::evaluate`] with the breakpoint searches started from `hints` (updated):
    /// the same coefficients, found faster when the variables moved little.
    #[inline(always)]
    pub fn evaluate_hinted(&self, vars: &AeroVars, hints: &mut LocateHints) -> AeroCoefficients {
        // The located cells live on the stack in an array just large enough (zeroing
        // a 48-entry array on every call cost more than a small model's arithmetic).
        match self.locators.len() {
            0 => self.evaluate_located::<0>(vars, hints),
            1..=8 => self.evaluate_located::<8>(vars, hints),
            9..=16 => self.evaluate_located::<16>(vars, hints),
            17..=MAX_LOCATORS => self.evaluate_located::<MAX_LOCATORS>(vars, hints),
            _ => {
                let mut acc = [0.0; 6];
                for t in &self.terms {
                    acc[t.coefficient as usize] += t.evaluate(vars);
                }
                Self::coefficients(acc)
            }
        }
    }

    #[inline]
    fn coefficients(acc: [f64; 6]) -> AeroCoefficients {
        // Indexed by `Coefficient as usize`: forces 0..3, moments 3..6.
        AeroCoefficients {
            force: [acc[0], acc[1], acc[2]],
            moment: [acc[3], acc[4], acc[5]],
        }
    }

    /// [`Self::evaluate`] with at most `N` locators.
    #[inline(always)]
    fn evaluate_located<const N: usize>(
        &self,
        vars: &AeroVars,
        hints: &mut LocateHints,
    ) -> AeroCoefficients {
        let (mut a0, mut a1, mut a2, mut a3, mut a4, mut a5) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut located = [(0usize, 0.0f64); N];
        for ((cell, (var, bp)), hint) in located.iter_mut().zip(&self.locators).zip(&mut hints.0) {
            *cell = bp.locate_hinted(vars.get(*var), hint);
        }
        // The variables, and 1.0 in slot `ONE` for missing factors (multiplying by it is
        // exact).
        let x = &vars.0;
        for p in &self.planned {
            let c = |k: u8| located[k as usize];
            let mut v = match &p.shape {
                Shape::Constant(c) => *c,
                Shape::T1 { data, ax } => crate::tables::cell1(data, c(*ax)),
                Shape::T2 {
                    data,
                    ax,
                    sx,
                    steps,
                } => {
                    let ((i, tx), (j, ty)) = (c(ax[0]), c(ax[1]));
                    crate::tables::cell2(data, i * sx + j, *steps, [tx, ty])
                }
                Shape::T3 {
                    data,
                    ax,
                    strides: [sx, sy],
                    steps,
                } => {
                    let ((i, tx), (j, ty), (l, tz)) = (c(ax[0]), c(ax[1]), c(ax[2]));
                    crate::tables::cell3(data, i * sx + j * sy + l, *steps, [tx, ty, tz])
                }
                Shape::General { term, ax } => {
                    let TermValue::Table { table, .. } = &self.terms[*term].value else {
                        unreachable!("aerofed internal bug: a general shape plans a table")
                    };
                    let n = table.dims();
                    let mut cells = [(0usize, 0.0f64); MAX_DIMS];
                    for (cell, &a) in cells.iter_mut().zip(ax).take(n) {
                        *cell = c(a);
                    }
                    table.interpolate(&cells[..n])
                }
            };
            for &f in &p.factors {
                v *= x[f as usize];
            }
            // Six accumulators in registers, not an array indexed by the coefficient:
            // through memory every term waited for the last store (store forwarding).
            // The sums are formed in the same order either way.
            match p.coefficient {
                Coefficient::Force0 => a0 += v,
                Coefficient::Force1 => a1 += v,
                Coefficient::Force2 => a2 += v,
                Coefficient::Cl => a3 += v,
                Coefficient::Cm => a4 += v,
                Coefficient::Cn => a5 += v,
            }
        }
        AeroCoefficients {
            force: [a0, a1, a2],
            moment: [a3, a4, a5],
        }
    }

    /// True when some term is a force coefficient's (a model of moments only has none).
    pub fn has_force_terms(&self) -> bool {
        self.terms.iter().any(|t| {
            matches!(
                t.coefficient,
                Coefficient::Force0 | Coefficient::Force1 | Coefficient::Force2
            )
        })
    }

    /// True when some term depends on `v` (as a table input or a factor).
    pub fn uses(&self, v: AeroVar) -> bool {
        self.terms.iter().any(|t| {
            t.factors.contains(&Some(v))
                || matches!(&t.value, TermValue::Table { table, inputs } if inputs[..table.dims()].contains(&v))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tables::Breakpoints;
    use std::sync::Arc;

    #[test]
    fn names_round_trip() {
        for v in AeroVar::ALL {
            assert_eq!(AeroVar::from_name(v.name()), Some(v));
            assert_eq!(AeroVar::ALL[v as usize], v);
        }
        assert_eq!(AeroVar::from_name("alpha_deg"), None);
        assert_eq!(Coefficient::from_name("CD", ForceAxes::Body), None);
    }

    #[test]
    fn build_up_sums_terms() {
        let bp = Arc::new(Breakpoints::new("alpha", vec![0.0, 0.2]).unwrap());
        let cl_alpha = GriddedTable::new("CL_alpha", vec![bp], vec![0.2, 1.2]).unwrap();
        let mut inputs = [AeroVar::Alpha; MAX_DIMS];
        inputs[0] = AeroVar::Alpha;
        let aero = TableAero::new(
            ForceAxes::Wind,
            vec![
                Term {
                    coefficient: Coefficient::Force2,
                    value: TermValue::Table {
                        table: cl_alpha,
                        inputs,
                    },
                    factors: [None; MAX_FACTORS],
                    label: "CL_alpha".into(),
                },
                Term {
                    coefficient: Coefficient::Force2,
                    value: TermValue::Constant(4.0),
                    factors: [Some(AeroVar::QHat), None, None],
                    label: "CLq".into(),
                },
                Term {
                    coefficient: Coefficient::Cm,
                    value: TermValue::Constant(-1.0),
                    factors: [Some(AeroVar::Elevator), Some(AeroVar::Gear), None],
                    label: "x".into(),
                },
            ],
        );
        let mut v = AeroVars::default();
        v.set(AeroVar::Alpha, 0.1);
        v.set(AeroVar::QHat, 0.01);
        v.set(AeroVar::Elevator, 0.5);
        v.set(AeroVar::Gear, 1.0);
        let c = aero.evaluate(&v);
        assert!((c.force[2] - (0.7 + 0.04)).abs() < 1e-15);
        assert_eq!(c.moment[1], -0.5);
        assert!(aero.uses(AeroVar::QHat) && aero.uses(AeroVar::Alpha) && !aero.uses(AeroVar::Beta));
    }

    /// The planned evaluation gives, bit for bit, the sum of [`Term::evaluate`] in file
    /// order: tables of one to four axes, axes of a single breakpoint, shared and unshared
    /// breakpoint sets, factors with gaps, inside and outside the tables' ranges, from
    /// fresh and from used hints.
    #[test]
    fn planned_evaluation_is_the_terms_sum() {
        let bp = |name: &str, v: Vec<f64>| Arc::new(Breakpoints::new(name, v).unwrap());
        let alpha = bp("alpha", vec![-0.3, -0.1, 0.0, 0.05, 0.1, 0.2, 0.4]);
        let beta = bp("beta", vec![-0.2, 0.0, 0.2]);
        let single = bp("flap", vec![0.3]);
        let mach = bp("mach", vec![0.0, 0.5, 0.9]);
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut table = |name: &str, axes: Vec<Arc<Breakpoints>>| {
            let n: usize = axes.iter().map(|a| a.len()).product();
            GriddedTable::new(name, axes, (0..n).map(|_| rnd()).collect()).unwrap()
        };
        let inputs = |v: &[AeroVar]| {
            let mut i = [AeroVar::Alpha; MAX_DIMS];
            i[..v.len()].copy_from_slice(v);
            i
        };
        use AeroVar::*;
        type Spec = (
            Coefficient,
            GriddedTable,
            Vec<AeroVar>,
            [Option<AeroVar>; 3],
        );
        let specs: Vec<Spec> = vec![
            (
                Coefficient::Force2,
                table("a", vec![alpha.clone()]),
                vec![Alpha],
                [None; 3],
            ),
            (
                Coefficient::Force2,
                table("s", vec![single.clone()]),
                vec![Flap],
                [Some(QHat), None, None],
            ),
            (
                Coefficient::Force0,
                table("ab", vec![alpha.clone(), beta.clone()]),
                vec![Alpha, Beta],
                [None, Some(Elevator), Some(Gear)],
            ),
            (
                Coefficient::Cm,
                table("as", vec![alpha.clone(), single.clone()]),
                vec![Alpha, Flap],
                [Some(Elevator); 3],
            ),
            (
                Coefficient::Cm,
                table("sa", vec![single.clone(), alpha.clone()]),
                vec![Flap, Alpha],
                [None; 3],
            ),
            (
                Coefficient::Cl,
                table("abm", vec![alpha.clone(), beta.clone(), mach.clone()]),
                vec![Alpha, Beta, Mach],
                [Some(PHat), None, None],
            ),
            (
                Coefficient::Cn,
                table("asm", vec![alpha.clone(), single.clone(), mach.clone()]),
                vec![Alpha, Flap, Mach],
                [None; 3],
            ),
            (
                Coefficient::Force1,
                table(
                    "abms",
                    vec![alpha.clone(), beta.clone(), mach.clone(), single.clone()],
                ),
                vec![Alpha, Beta, Mach, Flap],
                [Some(RHat), None, None],
            ),
            // The same breakpoints on another variable: a locator of its own.
            (
                Coefficient::Force1,
                table("b_as_alpha", vec![alpha.clone()]),
                vec![Beta],
                [None; 3],
            ),
        ];
        let mut terms: Vec<Term> = specs
            .into_iter()
            .map(|(coefficient, table, vars, factors)| Term {
                coefficient,
                value: TermValue::Table {
                    table,
                    inputs: inputs(&vars),
                },
                factors,
                label: String::new(),
            })
            .collect();
        terms.insert(
            3,
            Term {
                coefficient: Coefficient::Force0,
                value: TermValue::Constant(0.025),
                factors: [None, Some(Tas), None],
                label: String::new(),
            },
        );
        let aero = TableAero::new(ForceAxes::Wind, terms.clone());
        let mut hints = LocateHints::default();
        for k in 0..20_000 {
            let mut v = AeroVars::default();
            for x in v.0[..AeroVar::COUNT].iter_mut() {
                *x = rnd() * if k % 7 == 0 { 3.0 } else { 0.8 };
            }
            let mut want = [0.0; 6];
            for t in &terms {
                want[t.coefficient as usize] += t.evaluate(&v);
            }
            let got = if k % 2 == 0 {
                aero.evaluate_hinted(&v, &mut hints)
            } else {
                aero.evaluate(&v)
            };
            let got: Vec<u64> = got
                .force
                .iter()
                .chain(&got.moment)
                .map(|x| x.to_bits())
                .collect();
            let want: Vec<u64> = want.iter().map(|x| x.to_bits()).collect();
            assert_eq!(got, want, "at {:?}", v.values());
        }
    }
}
