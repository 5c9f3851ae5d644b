//! Aircraft definitions that refer to DAVE-ML (AIAA S-119) models.
//!
//! A definition (TOML, `format = "aerofed-daveml-vehicle-1"`, documented in
//! `tables/README.md`) names the DAVE-ML files for aerodynamics, propulsion and mass
//! properties, maps their signals onto the FDM's variables, and adds what DAVE-ML leaves
//! out: the engine's spool-up, the control travel and rate limits. The DAVE-ML files stay
//! where they are; the definition gives their directory, relative to itself.
//!
//! Units come from each DAVE-ML variable's own `units` attribute; a unit written in the
//! definition is a cross-check and must agree. A `sign = -1` reverses a convention.

use super::file::{ControlsSection, parse_controls, parse_entity_type, parse_trim_condition};
use super::{
    AeroModel, DaveAero, DaveEngine, DaveInput, LoadOptions, Propulsion, ReferenceGeometry, Spool,
    VehicleModel,
};
use crate::aero::AeroVar;
use crate::daveml::{DaveModel, VarIndex};
use crate::dynamics::MassProperties;
use crate::input::{InputError, SourceFile};
use crate::units::{Dimension, parse_unit};
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The format identifier of a DAVE-ML aircraft definition.
pub const FORMAT: &str = "aerofed-daveml-vehicle-1";

/// True when the text declares this format (a cheap check before full parsing).
pub fn is_daveml_definition(src: &SourceFile) -> bool {
    #[derive(Deserialize)]
    struct Probe {
        format: Option<String>,
    }
    matches!(toml::from_str::<toml::Table>(&src.text)
        .ok()
        .and_then(|t| Probe::deserialize(toml::Value::Table(t)).ok()), Some(Probe { format: Some(f) }) if f == FORMAT)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Definition {
    format: String,
    vehicle: VehicleSection,
    daveml: DaveSection,
    controls: Option<ControlsSection>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleSection {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    sources: Vec<String>,
    trim_condition: Option<Spanned<crate::aircraft::file::TrimConditionDef>>,
    dis_entity_type: Option<Spanned<Vec<u16>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DaveSection {
    path: Spanned<String>,
    aero: AeroDef,
    propulsion: Option<PropDef>,
    inertia: InertiaDef,
}

/// A signal of a DAVE-ML file: its varID, an optional unit cross-check and sign.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Signal {
    var: String,
    unit: Option<String>,
    #[serde(default = "one")]
    sign: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AeroDef {
    file: Spanned<String>,
    inputs: BTreeMap<String, Spanned<Signal>>,
    outputs: Spanned<AeroOutputs>,
    reference: Spanned<ReferenceDef>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AeroOutputs {
    cx: String,
    cy: String,
    cz: String,
    cl: String,
    cm: String,
    cn: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceDef {
    area: Signal,
    span: Signal,
    chord: Signal,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PropDef {
    file: Spanned<String>,
    power: Spanned<Signal>,
    alt_msl: Option<Spanned<Signal>>,
    mach: Option<Spanned<Signal>>,
    force: Spanned<Xyz>,
    moment: Spanned<Lmn>,
    spool: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Xyz {
    x: String,
    y: String,
    z: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Lmn {
    l: String,
    m: String,
    n: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InertiaDef {
    file: Spanned<String>,
    cg_pct_mac: Spanned<CgDef>,
    mass: Spanned<Signal>,
    ixx: Spanned<Signal>,
    iyy: Spanned<Signal>,
    izz: Spanned<Signal>,
    ixz: Spanned<Signal>,
    ixy: Spanned<Signal>,
    iyz: Spanned<Signal>,
    cg_wrt_mrc: Spanned<Xyz>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CgDef {
    var: String,
    default: f64,
}

/// A DAVE-ML model seen from a place in the definition, for wiring its signals and
/// reporting errors at that place.
struct At<'a> {
    src: &'a SourceFile,
    model: &'a DaveModel,
    span: std::ops::Range<usize>,
}

fn at<'a>(src: &'a SourceFile, model: &'a DaveModel, span: std::ops::Range<usize>) -> At<'a> {
    At { src, model, span }
}

impl At<'_> {
    fn var(&self, var_id: &str, field: &str) -> Result<VarIndex, InputError> {
        self.model.var_index(var_id).ok_or_else(|| {
            self.src
                .error(
                    self.span.clone(),
                    field,
                    format!("no variable `{var_id}` in {}", self.model.file_label()),
                )
                .into()
        })
    }

    /// The factor from the file's unit to SI for a signal expected to have `want`.
    fn file_to_si(
        &self,
        sig: &Signal,
        idx: VarIndex,
        field: &str,
        want: Dimension,
    ) -> Result<f64, InputError> {
        let units = &self.model.variable(idx).units;
        let (dim, factor) = parse_unit(units).ok_or_else(|| {
            self.src.error(
                self.span.clone(),
                field,
                format!(
                    "`{}` has units `{units}` that aerofed does not know",
                    sig.var
                ),
            )
        })?;
        if dim != want {
            return Err(self
                .src
                .error(
                    self.span.clone(),
                    field,
                    format!(
                        "`{}` is in `{units}` ({}), but this signal needs a {}",
                        sig.var,
                        dim.name(),
                        want.name()
                    ),
                )
                .into());
        }
        if let Some(u) = &sig.unit {
            match parse_unit(u) {
                Some((d, f)) if d == dim && (f - factor).abs() <= 1e-12 * factor.abs() => {}
                _ => {
                    return Err(self
                        .src
                        .error(
                            self.span.clone(),
                            field,
                            format!("unit `{u}` given, but `{}` is in `{units}`", sig.var),
                        )
                        .into());
                }
            }
        }
        if !(sig.sign == 1.0 || sig.sign == -1.0) {
            return Err(self
                .src
                .error(self.span.clone(), field, "sign must be 1 or -1")
                .into());
        }
        Ok(factor * sig.sign)
    }

    /// A constant output of the model (its value after one evaluation at the defaults).
    fn constant(&self, sig: &Signal, field: &str, want: Dimension) -> Result<f64, InputError> {
        let idx = self.var(&sig.var, field)?;
        let k = self.file_to_si(sig, idx, field, want)?;
        let mut st = self.model.new_state();
        self.model.evaluate(&mut st);
        Ok(st.get(idx) * k)
    }
}

fn load_file(
    src: &SourceFile,
    dir: &Path,
    file: &Spanned<String>,
    field: &str,
) -> Result<DaveModel, InputError> {
    let path = dir.join(file.get_ref());
    DaveModel::load(&path).map_err(|e| src.error_at(file, field, e.to_string()).into())
}

/// The FDM variable of an aero input name, and its dimension.
fn aero_var(name: &str) -> Option<(AeroVar, Dimension)> {
    let v = match name {
        "tas" => AeroVar::Tas,
        "alpha" => AeroVar::Alpha,
        "beta" => AeroVar::Beta,
        "mach" => AeroVar::Mach,
        "alt_msl" => AeroVar::AltMsl,
        "qbar" => AeroVar::Qbar,
        "p" => AeroVar::P,
        "q" => AeroVar::Q,
        "r" => AeroVar::R,
        "elevator" => AeroVar::Elevator,
        "aileron" => AeroVar::Aileron,
        "rudder" => AeroVar::Rudder,
        "flap" => AeroVar::Flap,
        other => AeroVar::from_name(other)?,
    };
    Some((v, v.dimension()))
}

/// Parses a DAVE-ML aircraft definition and loads the files it names.
pub fn parse_daveml_vehicle(
    src: &SourceFile,
    options: &LoadOptions,
) -> Result<VehicleModel, InputError> {
    let d: Definition = src.parse_toml()?;
    debug_assert_eq!(d.format, FORMAT);
    let base = src.path.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir: PathBuf = base.join(d.daveml.path.get_ref());
    if !dir.is_dir() {
        return Err(src
            .error_at(
                &d.daveml.path,
                "daveml.path",
                format!(
                    "directory {} does not exist (the path is relative to this file)",
                    dir.display()
                ),
            )
            .into());
    }

    // Aerodynamics.
    let a = &d.daveml.aero;
    let aero = load_file(src, &dir, &a.file, "daveml.aero.file")?;
    let mut inputs = Vec::new();
    for (name, sig) in &a.inputs {
        let field = format!("daveml.aero.inputs.{name}");
        let (var, dim) = aero_var(name).ok_or_else(|| {
            src.error_at(
                sig,
                &field,
                format!("`{name}` is not an FDM variable aerofed can feed"),
            )
        })?;
        let here = at(src, &aero, sig.span());
        let index = here.var(&sig.get_ref().var, &field)?;
        let k = here.file_to_si(sig.get_ref(), index, &field, dim)?;
        inputs.push(DaveInput {
            var,
            index,
            scale: 1.0 / k,
        });
    }
    let o = a.outputs.get_ref();
    let here = at(src, &aero, a.outputs.span());
    let outputs = [
        here.var(&o.cx, "daveml.aero.outputs.cx")?,
        here.var(&o.cy, "daveml.aero.outputs.cy")?,
        here.var(&o.cz, "daveml.aero.outputs.cz")?,
        here.var(&o.cl, "daveml.aero.outputs.cl")?,
        here.var(&o.cm, "daveml.aero.outputs.cm")?,
        here.var(&o.cn, "daveml.aero.outputs.cn")?,
    ];
    let r = a.reference.get_ref();
    let here = at(src, &aero, a.reference.span());
    let area_m2 = here.constant(&r.area, "daveml.aero.reference.area", Dimension::Area)?;
    let span_m = here.constant(&r.span, "daveml.aero.reference.span", Dimension::Length)?;
    let chord_m = here.constant(&r.chord, "daveml.aero.reference.chord", Dimension::Length)?;
    for (v, f) in [(area_m2, "area"), (span_m, "span"), (chord_m, "chord")] {
        if !(v.is_finite() && v > 0.0) {
            return Err(src
                .error_at(
                    &a.reference,
                    &format!("daveml.aero.reference.{f}"),
                    format!("must be positive, got {v}"),
                )
                .into());
        }
    }

    // Mass properties at the requested CG.
    let i = &d.daveml.inertia;
    let inertia = load_file(src, &dir, &i.file, "daveml.inertia.file")?;
    let cg_def = i.cg_pct_mac.get_ref();
    let cg_pct = options.cg_pct_mac.unwrap_or(cg_def.default);
    if !(cg_pct.is_finite() && (0.0..=100.0).contains(&cg_pct)) {
        return Err(src
            .error_at(
                &i.cg_pct_mac,
                "daveml.inertia.cg_pct_mac",
                format!("CG {cg_pct} % MAC is outside 0-100"),
            )
            .into());
    }
    let cg_idx =
        at(src, &inertia, i.cg_pct_mac.span()).var(&cg_def.var, "daveml.inertia.cg_pct_mac")?;
    let mut st = inertia.new_state();
    st.set(cg_idx, cg_pct);
    inertia.evaluate(&mut st);
    let get = |sig: &Spanned<Signal>, name: &str, dim: Dimension| -> Result<f64, InputError> {
        let here = at(src, &inertia, sig.span());
        let field = format!("daveml.inertia.{name}");
        let idx = here.var(&sig.get_ref().var, &field)?;
        let k = here.file_to_si(sig.get_ref(), idx, &field, dim)?;
        Ok(st.get(idx) * k)
    };
    let mass = MassProperties::new(
        get(&i.mass, "mass", Dimension::Mass)?,
        get(&i.ixx, "ixx", Dimension::Inertia)?,
        get(&i.iyy, "iyy", Dimension::Inertia)?,
        get(&i.izz, "izz", Dimension::Inertia)?,
        get(&i.ixy, "ixy", Dimension::Inertia)?,
        get(&i.ixz, "ixz", Dimension::Inertia)?,
        get(&i.iyz, "iyz", Dimension::Inertia)?,
    )
    .map_err(|e| src.error_at(&i.mass, "daveml.inertia", e.to_string()))?;
    let c = i.cg_wrt_mrc.get_ref();
    let here = at(src, &inertia, i.cg_wrt_mrc.span());
    let mut cg = [0.0; 3];
    for (k, (var, name)) in [(&c.x, "x"), (&c.y, "y"), (&c.z, "z")]
        .into_iter()
        .enumerate()
    {
        let field = format!("daveml.inertia.cg_wrt_mrc.{name}");
        let idx = here.var(var, &field)?;
        let sig = Signal {
            var: var.clone(),
            unit: None,
            sign: 1.0,
        };
        cg[k] = st.get(idx) * here.file_to_si(&sig, idx, &field, Dimension::Length)?;
    }
    // Structural frame: origin at the moment reference point, body axes.
    let cg_m = Vector3::from(cg);

    // Propulsion.
    let propulsion = match &d.daveml.propulsion {
        None => Propulsion::None,
        Some(p) => {
            let prop = load_file(src, &dir, &p.file, "daveml.propulsion.file")?;
            let pat = |s: std::ops::Range<usize>| at(src, &prop, s);
            let pw = p.power.get_ref();
            let power_pct = pat(p.power.span()).var(&pw.var, "daveml.propulsion.power")?;
            let units = &prop.variable(power_pct).units;
            if units != "pct" {
                return Err(src
                    .error_at(
                        &p.power,
                        "daveml.propulsion.power",
                        format!(
                            "`{}` is in `{units}`; a power input in percent (pct) is needed",
                            pw.var
                        ),
                    )
                    .into());
            }
            let alt = match &p.alt_msl {
                None => None,
                Some(s) => {
                    let l = pat(s.span());
                    let idx = l.var(&s.get_ref().var, "daveml.propulsion.alt_msl")?;
                    Some((
                        idx,
                        1.0 / l.file_to_si(
                            s.get_ref(),
                            idx,
                            "daveml.propulsion.alt_msl",
                            Dimension::Length,
                        )?,
                    ))
                }
            };
            let mach = match &p.mach {
                None => None,
                Some(s) => {
                    let l = pat(s.span());
                    let idx = l.var(&s.get_ref().var, "daveml.propulsion.mach")?;
                    l.file_to_si(s.get_ref(), idx, "daveml.propulsion.mach", Dimension::None)?;
                    Some(idx)
                }
            };
            let f = p.force.get_ref();
            let m = p.moment.get_ref();
            let lf = pat(p.force.span());
            let lm = pat(p.moment.span());
            let outputs = [
                lf.var(&f.x, "daveml.propulsion.force.x")?,
                lf.var(&f.y, "daveml.propulsion.force.y")?,
                lf.var(&f.z, "daveml.propulsion.force.z")?,
                lm.var(&m.l, "daveml.propulsion.moment.l")?,
                lm.var(&m.m, "daveml.propulsion.moment.m")?,
                lm.var(&m.n, "daveml.propulsion.moment.n")?,
            ];
            let unit_sig = |v: &str| Signal {
                var: v.to_string(),
                unit: None,
                sign: 1.0,
            };
            let force_to_n = lf.file_to_si(
                &unit_sig(&f.x),
                outputs[0],
                "daveml.propulsion.force",
                Dimension::Force,
            )?;
            let moment_to_nm = lm.file_to_si(
                &unit_sig(&m.l),
                outputs[3],
                "daveml.propulsion.moment",
                Dimension::Moment,
            )?;
            let spool = match p.spool.get_ref().as_str() {
                "instant" => Spool::Instant,
                "stevens-lewis-f16" => Spool::StevensLewisF16,
                other => {
                    return Err(src
                        .error_at(
                            &p.spool,
                            "daveml.propulsion.spool",
                            format!(
                                "unknown spool model `{other}` (known: instant, stevens-lewis-f16)"
                            ),
                        )
                        .into());
                }
            };
            Propulsion::DaveMl(Box::new(DaveEngine {
                model: prop,
                power_pct,
                alt,
                mach,
                outputs,
                force_to_n,
                moment_to_nm,
                position_m: Vector3::zeros(),
                spool,
            }))
        }
    };
    let controls = parse_controls(src, d.controls.as_ref())?;
    let mut description = d.vehicle.description.trim().to_string();
    if !d.vehicle.sources.is_empty() {
        description.push_str("\nSources: ");
        description.push_str(&d.vehicle.sources.join("; "));
    }
    let trim_condition = parse_trim_condition(src, &d.vehicle.trim_condition)?;
    let dis_entity_type = parse_entity_type(src, &d.vehicle.dis_entity_type)?;
    Ok(VehicleModel {
        name: d.vehicle.name,
        description,
        mass,
        cg_m,
        reference: ReferenceGeometry {
            area_m2,
            span_m,
            chord_m,
            mrc_m: Vector3::zeros(),
        },
        aero: AeroModel::DaveMl(Box::new(DaveAero {
            model: aero,
            inputs,
            outputs,
        })),
        propulsion,
        gear: None,
        controls,
        flow_angles_needed: true,
        flow_rates_needed: false,
        mach_needed: true,
        aero_forces_needed: true,
        height_over_span_needed: true,
        trim_condition,
        dis_entity_type,
    })
}
