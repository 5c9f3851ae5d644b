//! Vehicle and aircraft model data: mass, reference geometry, aerodynamics, propulsion,
//! control limits (and, as they land, landing gear). Immutable once loaded.
//!
//! Two file formats describe a vehicle (both documented in `tables/README.md`): the
//! project's own table format ([`file::load_vehicle`]), and an aircraft definition that
//! refers to DAVE-ML files and maps their signals onto the FDM
//! ([`daveml_vehicle::parse_daveml_vehicle`]). [`load`] picks the right one.

pub mod controls;
pub mod daveml_vehicle;
pub mod file;

pub use controls::{ControlLimits, Controls, Limit, MAX_ENGINES};

use crate::aero::{AeroCoefficients, AeroVar, AeroVars, ForceAxes, TableAero};
use crate::daveml::{DaveModel, DaveState, VarIndex};
use crate::dynamics::MassProperties;
use crate::input::InputError;
use nalgebra::Vector3;
use std::path::Path;

/// Options applied when a vehicle is loaded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadOptions {
    /// Centre of mass in percent of the mean aerodynamic chord, for vehicles whose mass
    /// model takes it as an input (the F-16). `None`: the file's default.
    pub cg_pct_mac: Option<f64>,
    /// Where to find the DAVE-ML files of a DAVE-ML definition, instead of the
    /// definition's own `daveml.path`.
    pub daveml_dir: Option<std::path::PathBuf>,
}

/// Loads a vehicle file of either format (see the module docs).
pub fn load(path: &Path, options: &LoadOptions) -> Result<VehicleModel, InputError> {
    let src = crate::input::SourceFile::read(path)?;
    if daveml_vehicle::is_daveml_definition(&src) {
        daveml_vehicle::parse_daveml_vehicle(&src, options)
    } else {
        file::parse_vehicle(&src)
    }
}

/// Reference geometry for the aerodynamic coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceGeometry {
    /// Reference (wing) area, m².
    pub area_m2: f64,
    /// Reference span (lateral-directional moments and rates), m.
    pub span_m: f64,
    /// Reference chord (pitching moment and rate), m.
    pub chord_m: f64,
    /// Moment reference point, structural frame (body axes from the vehicle's datum), m.
    pub mrc_m: Vector3<f64>,
}

/// An input of a DAVE-ML model fed from an FDM variable: `file value = SI value × scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DaveInput {
    /// The FDM variable.
    pub var: AeroVar,
    /// The model's input variable.
    pub index: VarIndex,
    /// SI-to-file unit factor, with the sign convention folded in.
    pub scale: f64,
}

/// A DAVE-ML aerodynamic model giving body-axis force and moment coefficients.
#[derive(Debug, Clone)]
pub struct DaveAero {
    /// The compiled model.
    pub model: DaveModel,
    /// Its inputs, wired to FDM variables.
    pub inputs: Vec<DaveInput>,
    /// `C_X, C_Y, C_Z, C_l, C_m, C_n` outputs (body axes, about the moment reference point).
    pub outputs: [VarIndex; 6],
}

impl DaveAero {
    /// Evaluates the coefficients at `vars`, using `state` as the model's working memory.
    #[inline]
    pub fn evaluate(&self, state: &mut DaveState, vars: &AeroVars) -> AeroCoefficients {
        for i in &self.inputs {
            state.set(i.index, vars.get(i.var) * i.scale);
        }
        self.model.evaluate(state);
        let o = &self.outputs;
        AeroCoefficients {
            force: [state.get(o[0]), state.get(o[1]), state.get(o[2])],
            moment: [state.get(o[3]), state.get(o[4]), state.get(o[5])],
        }
    }
}

/// The aerodynamic model of a vehicle.
#[derive(Debug, Clone)]
pub enum AeroModel {
    /// No aerodynamic forces or moments.
    None,
    /// The table-driven build-up of [`crate::aero::coefficients`].
    Table(TableAero),
    /// A DAVE-ML model (body-axis coefficients).
    DaveMl(Box<DaveAero>),
}

impl AeroModel {
    /// The axes of the force coefficients.
    pub fn force_axes(&self) -> ForceAxes {
        match self {
            AeroModel::Table(t) => t.force_axes,
            AeroModel::None | AeroModel::DaveMl(_) => ForceAxes::Body,
        }
    }

    /// Whether the model has α̇ or β̇ terms, so the step must compute the flow-angle rates.
    pub fn needs_flow_rates(&self) -> bool {
        self.reads(AeroVar::AlphaDotHat) || self.reads(AeroVar::BetaDotHat)
    }

    /// Whether the model reads the variable `v`.
    pub fn reads(&self, v: AeroVar) -> bool {
        match self {
            AeroModel::None => false,
            AeroModel::Table(t) => t.uses(v),
            AeroModel::DaveMl(d) => d.inputs.iter().any(|i| i.var == v),
        }
    }

    /// Whether the model has force coefficients (a model of moments only, like the NESC
    /// brick's damping, has none, so the step need not turn a zero force into body axes).
    pub fn has_forces(&self) -> bool {
        match self {
            AeroModel::None => false,
            AeroModel::Table(t) => t.has_force_terms(),
            AeroModel::DaveMl(_) => true,
        }
    }

    /// Whether the model reads the flow angles (alpha, beta), so the step must compute them.
    pub fn needs_flow_angles(&self) -> bool {
        self.reads(AeroVar::Alpha) || self.reads(AeroVar::Beta) || self.reads(AeroVar::AbsBeta)
    }
}

/// How an engine's delivered power follows the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spool {
    /// Delivered power equals the command.
    Instant,
    /// The F-16 engine power lag of Stevens & Lewis (*Aircraft Control and Simulation*,
    /// 2nd ed., 2003, the F-16 model's `PDOT`/`RTAU`): a first-order lag whose time
    /// constant depends on how far the power is from the command (1 s⁻¹ within 25 %,
    /// 0.1 s⁻¹ beyond 50 %), with the afterburner step at 50 %.
    StevensLewisF16,
}

impl Spool {
    /// The rate of delivered power (percent/s) for a command, both in percent (0-100).
    #[inline]
    pub fn power_rate_pct_s(self, power_pct: f64, command_pct: f64) -> f64 {
        match self {
            Spool::Instant => 0.0,
            Spool::StevensLewisF16 => {
                let rtau = |dp: f64| {
                    if dp <= 25.0 {
                        1.0
                    } else if dp >= 50.0 {
                        0.1
                    } else {
                        1.9 - 0.036 * dp
                    }
                };
                let (target, t_inv) = if command_pct >= 50.0 {
                    if power_pct >= 50.0 {
                        (command_pct, 5.0)
                    } else {
                        (60.0, rtau(60.0 - power_pct))
                    }
                } else if power_pct >= 50.0 {
                    (40.0, 5.0)
                } else {
                    (command_pct, rtau(command_pct - power_pct))
                };
                t_inv * (target - power_pct)
            }
        }
    }
}

/// A DAVE-ML propulsion model (steady-state thrust from power, altitude and Mach).
#[derive(Debug, Clone)]
pub struct DaveEngine {
    /// The compiled model.
    pub model: DaveModel,
    /// Power input (percent, 0-100).
    pub power_pct: VarIndex,
    /// Altitude input and its SI-to-file factor.
    pub alt: Option<(VarIndex, f64)>,
    /// Mach input.
    pub mach: Option<VarIndex>,
    /// Force X, Y, Z and moment L, M, N outputs (body axes).
    pub outputs: [VarIndex; 6],
    /// File-to-SI factor of the force outputs.
    pub force_to_n: f64,
    /// File-to-SI factor of the moment outputs.
    pub moment_to_nm: f64,
    /// Where the force acts, structural frame, m.
    pub position_m: Vector3<f64>,
    /// How delivered power follows the throttle.
    pub spool: Spool,
}

/// Integrated states per piston engine: shaft speed, blade angle, governor integral.
pub const PISTON_STATES: usize = 3;

/// Propulsion of a vehicle.
#[derive(Debug, Clone)]
pub enum Propulsion {
    /// No engines.
    None,
    /// One DAVE-ML engine model.
    DaveMl(Box<DaveEngine>),
    /// Piston engines with constant-speed propellers ([`crate::propulsion`]), at most
    /// [`MAX_ENGINES`]. Engine `i` keeps its states in `aux[3i..3i+3]`.
    Piston(
        Vec<(
            crate::propulsion::EngineInstallation,
            crate::propulsion::PropulsionModel,
        )>,
    ),
}

impl Propulsion {
    /// Number of engines.
    pub fn engine_count(&self) -> usize {
        match self {
            Propulsion::None => 0,
            Propulsion::DaveMl(_) => 1,
            Propulsion::Piston(e) => e.len(),
        }
    }

    /// Number of integrated propulsion states.
    pub fn state_count(&self) -> usize {
        match self {
            Propulsion::None => 0,
            Propulsion::DaveMl(e) => usize::from(e.spool != Spool::Instant),
            Propulsion::Piston(e) => PISTON_STATES * e.len(),
        }
    }
}

/// A vehicle: everything the step needs to know about it, in SI units.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    /// Short name.
    pub name: String,
    /// What it is and where its data comes from.
    pub description: String,
    /// Mass and inertia about the centre of mass.
    pub mass: MassProperties,
    /// Centre of mass, structural frame (body axes from the vehicle's datum), m.
    pub cg_m: Vector3<f64>,
    /// Reference geometry.
    pub reference: ReferenceGeometry,
    /// Aerodynamics.
    pub aero: AeroModel,
    /// Propulsion.
    pub propulsion: Propulsion,
    /// Control travel and rate limits.
    pub controls: ControlLimits,
    /// Landing gear, if the vehicle has any.
    pub gear: Option<crate::gear::GearModel>,
    /// Whether the aerodynamics read alpha or beta ([`AeroModel::needs_flow_angles`],
    /// computed once at load so that the step does not search the terms).
    pub flow_angles_needed: bool,
    /// Whether the aerodynamics have α̇ or β̇ terms (computed once at load).
    pub flow_rates_needed: bool,
    /// Whether the aerodynamics or the propulsion read the Mach number (computed once at
    /// load).
    ///
    /// This and the next two spare a vehicle's stages what it does not read. On the
    /// NESC brick, leaving out the Mach number (a square root and a division) took 11 to
    /// 21 ns off a 300 ns step in A/B runs, more than its instructions' share: the
    /// divider is one unit, shared by the divisions the derivative waits for (a likely
    /// reason, not a measured one: this host has no performance counters). The outputs
    /// ([`crate::sim::Simulation::evaluate`]) carry every value always.
    pub mach_needed: bool,
    /// Whether the aerodynamics have force coefficients ([`AeroModel::has_forces`]).
    pub aero_forces_needed: bool,
    /// Whether the aerodynamics read the height over the span (ground effect).
    pub height_over_span_needed: bool,
    /// The DIS entity type (kind, domain, country, category, subcategory, specific,
    /// extra) the federate publishes; `[1, 2, 0, 0, 0, 0, 0]` (an air platform) when the
    /// file does not say.
    pub dis_entity_type: [u16; 7],
    /// A representative trimmed flight condition (altitude m, true airspeed m/s) that
    /// `aerofed bench step` and `aerofed fly` use when none is given.
    pub trim_condition: Option<(f64, f64)>,
}

impl VehicleModel {
    /// Fresh working memory for evaluating this model (allocated once, reused every step).
    pub fn scratch(&self) -> Scratch {
        Scratch {
            aero: match &self.aero {
                AeroModel::DaveMl(d) => Some(d.model.new_state()),
                _ => None,
            },
            propulsion: match &self.propulsion {
                Propulsion::DaveMl(e) => Some(e.model.new_state()),
                Propulsion::None | Propulsion::Piston(_) => None,
            },
            aero_hints: Default::default(),
            engine_hints: Default::default(),
        }
    }
}

/// Working memory of a model's evaluation (the value slots of its DAVE-ML models, the
/// table searches' hints). Nothing in it changes a result: any evaluation may use any
/// scratch of the same model.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// The aero model's slots.
    pub aero: Option<DaveState>,
    /// The propulsion model's slots.
    pub propulsion: Option<DaveState>,
    /// Where the table aero model's breakpoint searches ended last time.
    pub aero_hints: crate::aero::coefficients::LocateHints,
    /// Where each piston engine's table searches ended last time.
    pub engine_hints: [crate::propulsion::EngineHints; MAX_ENGINES],
}
