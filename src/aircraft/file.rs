//! The vehicle file format (TOML): see `tables/README.md` for the documented schema.
//!
//! Every quantity carries its unit (`{ value = 1.0, unit = "slug" }`) and is converted to
//! SI here, at the edge. Unknown fields, missing fields, wrong units, non-finite numbers,
//! breakpoints that do not increase and tables whose data count does not match their
//! breakpoints are errors naming the file, the line and the field.

use crate::aero::coefficients::{Coefficient, MAX_FACTORS, Term, TermValue};
use crate::aero::{AeroVar, ForceAxes, TableAero};
use crate::aircraft::{
    AeroModel, ControlLimits, Limit, Propulsion, ReferenceGeometry, VehicleModel,
};
use crate::dynamics::MassProperties;
use crate::input::{InputError, Quantity, SourceFile, Vec3Quantity, unit_factor};
use crate::tables::{Breakpoints, GriddedTable, MAX_DIMS};
use crate::units::Dimension;
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use toml::Spanned;

/// The format identifier every vehicle file starts with.
pub const FORMAT: &str = "aerofed-vehicle-1";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    format: Spanned<String>,
    vehicle: VehicleSection,
    mass: MassSection,
    reference: ReferenceSection,
    aero: Option<AeroSection>,
    controls: Option<ControlsSection>,
    propulsion: Option<Spanned<crate::propulsion::file::PropulsionSection>>,
    gear: Option<Spanned<crate::gear::file::GearSection>>,
}

/// The `[controls]` section: travel and rate limits (shared by both vehicle formats).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ControlsSection {
    elevator: Option<Spanned<LimitDef>>,
    aileron: Option<Spanned<LimitDef>>,
    rudder: Option<Spanned<LimitDef>>,
    flap: Option<Spanned<LimitDef>>,
    pitch_trim: Option<Spanned<LimitDef>>,
    throttle: Option<Spanned<LimitDef>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitDef {
    min: Spanned<Quantity>,
    max: Spanned<Quantity>,
    rate: Option<Spanned<Quantity>>,
}

/// `[vehicle] trim_condition = { alt = {..}, tas = {..} }`: a representative condition.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TrimConditionDef {
    alt: Spanned<Quantity>,
    tas: Spanned<Quantity>,
}

/// Converts an optional trim condition to (altitude m, true airspeed m/s).
pub(crate) fn parse_trim_condition(
    src: &SourceFile,
    t: &Option<Spanned<TrimConditionDef>>,
) -> Result<Option<(f64, f64)>, InputError> {
    let Some(t) = t else { return Ok(None) };
    let d = t.get_ref();
    let alt = src.si(&d.alt, "vehicle.trim_condition.alt", Dimension::Length)?;
    let tas = src.si(&d.tas, "vehicle.trim_condition.tas", Dimension::Speed)?;
    if tas <= 0.0 {
        return Err(src
            .error_at(&d.tas, "vehicle.trim_condition.tas", "must be positive")
            .into());
    }
    Ok(Some((alt, tas)))
}

/// Checks `[vehicle] dis_entity_type` (seven numbers; country up to 65535, the others
/// up to 255).
pub(crate) fn parse_entity_type(
    src: &SourceFile,
    t: &Option<Spanned<Vec<u16>>>,
) -> Result<[u16; 7], InputError> {
    let Some(t) = t else {
        return Ok([1, 2, 0, 0, 0, 0, 0]);
    };
    let v = t.get_ref();
    if v.len() != 7 {
        return Err(src
            .error_at(t, "vehicle.dis_entity_type", format!("7 numbers (kind, domain, country, category, subcategory, specific, extra), found {}", v.len()))
            .into());
    }
    if v.iter().enumerate().any(|(i, &x)| i != 2 && x > 255) {
        return Err(src
            .error_at(
                t,
                "vehicle.dis_entity_type",
                "all but the country must be 0-255",
            )
            .into());
    }
    Ok([v[0], v[1], v[2], v[3], v[4], v[5], v[6]])
}

/// Converts a `[controls]` section (absent: the defaults of [`ControlLimits`]).
pub(crate) fn parse_controls(
    src: &SourceFile,
    c: Option<&ControlsSection>,
) -> Result<ControlLimits, InputError> {
    let mut out = ControlLimits::default();
    let Some(c) = c else { return Ok(out) };
    let (angle, fraction) = (Dimension::Angle, Dimension::None);
    let entries: [(&str, &Option<Spanned<LimitDef>>, &mut Limit, Dimension); 6] = [
        ("elevator", &c.elevator, &mut out.elevator, angle),
        ("aileron", &c.aileron, &mut out.aileron, angle),
        ("rudder", &c.rudder, &mut out.rudder, angle),
        ("flap", &c.flap, &mut out.flap, angle),
        ("pitch_trim", &c.pitch_trim, &mut out.pitch_trim, angle),
        ("throttle", &c.throttle, &mut out.throttle, fraction),
    ];
    for (name, def, limit, pos_dim) in entries {
        let Some(def) = def else { continue };
        let d = def.get_ref();
        let field = format!("controls.{name}");
        let min = src.si(&d.min, &format!("{field}.min"), pos_dim)?;
        let max = src.si(&d.max, &format!("{field}.max"), pos_dim)?;
        if min >= max {
            return Err(src.error_at(def, &field, "min must be below max").into());
        }
        let rate_dim = if pos_dim == Dimension::Angle {
            Dimension::AngularRate
        } else {
            Dimension::None
        };
        let rate_per_s = match &d.rate {
            None => None,
            Some(r) => {
                let v = src.si(r, &format!("{field}.rate"), rate_dim)?;
                if v <= 0.0 {
                    return Err(src
                        .error_at(r, &format!("{field}.rate"), "must be positive")
                        .into());
                }
                Some(v)
            }
        };
        *limit = Limit {
            min,
            max,
            rate_per_s,
        };
    }
    Ok(out)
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
struct MassSection {
    mass: Spanned<Quantity>,
    ixx: Spanned<Quantity>,
    iyy: Spanned<Quantity>,
    izz: Spanned<Quantity>,
    ixy: Option<Spanned<Quantity>>,
    ixz: Option<Spanned<Quantity>>,
    iyz: Option<Spanned<Quantity>>,
    cg: Option<Spanned<Vec3Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceSection {
    area: Spanned<Quantity>,
    span: Option<Spanned<Quantity>>,
    chord: Option<Spanned<Quantity>>,
    moment_reference: Option<Spanned<Vec3Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AeroSection {
    force_axes: Spanned<String>,
    #[serde(default)]
    breakpoints: BTreeMap<String, Spanned<BreakpointDef>>,
    #[serde(default)]
    tables: BTreeMap<String, Spanned<TableDef>>,
    #[serde(default)]
    terms: Vec<Spanned<TermDef>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BreakpointDef {
    variable: Spanned<String>,
    unit: Spanned<String>,
    values: Spanned<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableDef {
    axes: Spanned<Vec<String>>,
    data: Spanned<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TermDef {
    name: String,
    coefficient: Spanned<String>,
    value: Option<Spanned<f64>>,
    table: Option<Spanned<String>>,
    times: Option<Spanned<Vec<String>>>,
    unit: Option<Spanned<String>>,
}

/// Reads and validates a vehicle file of this format (see also [`crate::aircraft::load`],
/// which accepts either format).
pub fn load_vehicle(path: &Path) -> Result<VehicleModel, InputError> {
    let src = SourceFile::read(path)?;
    parse_vehicle(&src)
}

/// Parses and validates a vehicle file already in memory.
pub fn parse_vehicle(src: &SourceFile) -> Result<VehicleModel, InputError> {
    let f: VehicleFile = src.parse_toml()?;
    if f.format.get_ref() != FORMAT {
        return Err(src
            .error_at(
                &f.format,
                "format",
                format!("expected \"{FORMAT}\", found \"{}\"", f.format.get_ref()),
            )
            .into());
    }
    let m = &f.mass;
    let inertia = Dimension::Inertia;
    let mass = MassProperties::new(
        src.si(&m.mass, "mass.mass", Dimension::Mass)?,
        src.si(&m.ixx, "mass.ixx", inertia)?,
        src.si(&m.iyy, "mass.iyy", inertia)?,
        src.si(&m.izz, "mass.izz", inertia)?,
        src.si_or(&m.ixy, "mass.ixy", inertia, 0.0)?,
        src.si_or(&m.ixz, "mass.ixz", inertia, 0.0)?,
        src.si_or(&m.iyz, "mass.iyz", inertia, 0.0)?,
    )
    .map_err(|e| src.error_at(&m.mass, "mass", e.to_string()))?;
    let cg_m = match &m.cg {
        Some(v) => src.si3(v, "mass.cg", Dimension::Length)?,
        None => Vector3::zeros(),
    };
    let r = &f.reference;
    let area_m2 = src.si(&r.area, "reference.area", Dimension::Area)?;
    if area_m2 <= 0.0 {
        return Err(src
            .error_at(&r.area, "reference.area", "must be positive")
            .into());
    }
    let reference = ReferenceGeometry {
        area_m2,
        span_m: src.si_or(&r.span, "reference.span", Dimension::Length, 0.0)?,
        chord_m: src.si_or(&r.chord, "reference.chord", Dimension::Length, 0.0)?,
        mrc_m: match &r.moment_reference {
            Some(v) => src.si3(v, "reference.moment_reference", Dimension::Length)?,
            None => cg_m,
        },
    };
    let aero = match &f.aero {
        None => AeroModel::None,
        Some(a) => AeroModel::Table(parse_aero(src, a, &reference)?),
    };
    let mut description = f.vehicle.description.trim().to_string();
    if !f.vehicle.sources.is_empty() {
        description.push_str("\nSources: ");
        description.push_str(&f.vehicle.sources.join("; "));
    }
    let controls = parse_controls(src, f.controls.as_ref())?;
    let propulsion = match &f.propulsion {
        None => Propulsion::None,
        Some(p) => {
            let engines = crate::propulsion::file::parse_propulsion(src, p.get_ref())?;
            if engines.len() > crate::aircraft::MAX_ENGINES {
                return Err(src
                    .error_at(
                        p,
                        "propulsion.engine",
                        format!(
                            "{} engines; at most {} are supported",
                            engines.len(),
                            crate::aircraft::MAX_ENGINES
                        ),
                    )
                    .into());
            }
            if engines.is_empty() {
                Propulsion::None
            } else {
                Propulsion::Piston(engines)
            }
        }
    };
    let gear = match &f.gear {
        None => None,
        Some(g) => Some(crate::gear::file::parse_gear(src, g.get_ref(), g.span())?),
    };
    let mach_needed = aero.reads(AeroVar::Mach) || matches!(propulsion, Propulsion::DaveMl(_));
    Ok(VehicleModel {
        name: f.vehicle.name.clone(),
        description,
        mass,
        cg_m,
        reference,
        propulsion,
        gear,
        flow_angles_needed: aero.needs_flow_angles(),
        flow_rates_needed: aero.needs_flow_rates(),
        mach_needed,
        aero_forces_needed: aero.has_forces(),
        height_over_span_needed: aero.reads(AeroVar::HeightAglOverSpan),
        trim_condition: parse_trim_condition(src, &f.vehicle.trim_condition)?,
        dis_entity_type: parse_entity_type(src, &f.vehicle.dis_entity_type)?,
        controls,
        aero,
    })
}

fn parse_aero(
    src: &SourceFile,
    a: &AeroSection,
    reference: &ReferenceGeometry,
) -> Result<TableAero, InputError> {
    let force_axes = match a.force_axes.get_ref().as_str() {
        "wind" => ForceAxes::Wind,
        "body" => ForceAxes::Body,
        other => {
            return Err(src
                .error_at(
                    &a.force_axes,
                    "aero.force_axes",
                    format!("expected \"wind\" or \"body\", found \"{other}\""),
                )
                .into());
        }
    };
    // Breakpoint sets, converted to SI.
    let mut bps: BTreeMap<&str, (AeroVar, Arc<Breakpoints>)> = BTreeMap::new();
    for (name, def) in &a.breakpoints {
        let field = format!("aero.breakpoints.{name}");
        let d = def.get_ref();
        let var = AeroVar::from_name(d.variable.get_ref()).ok_or_else(|| {
            src.error_at(
                &d.variable,
                &format!("{field}.variable"),
                format!(
                    "unknown variable `{}` (known: {})",
                    d.variable.get_ref(),
                    var_names()
                ),
            )
        })?;
        let factor = unit_factor(d.unit.get_ref(), var.dimension()).map_err(|p| {
            src.error_at(
                &d.unit,
                &format!("{field}.unit"),
                format!("{p} (variable `{}`)", var.name()),
            )
        })?;
        let values = d.values.get_ref().iter().map(|v| v * factor).collect();
        let b = Breakpoints::new(name.clone(), values)
            .map_err(|e| src.error_at(&d.values, &format!("{field}.values"), e.to_string()))?;
        bps.insert(name.as_str(), (var, Arc::new(b)));
    }
    // Tables over those sets.
    let mut tables: BTreeMap<&str, (GriddedTable, [AeroVar; MAX_DIMS])> = BTreeMap::new();
    for (name, def) in &a.tables {
        let field = format!("aero.tables.{name}");
        let d = def.get_ref();
        let mut axes = Vec::new();
        let mut inputs = [AeroVar::Alpha; MAX_DIMS];
        if d.axes.get_ref().len() > MAX_DIMS {
            return Err(src
                .error_at(
                    &d.axes,
                    &format!("{field}.axes"),
                    format!("at most {MAX_DIMS} axes"),
                )
                .into());
        }
        for (k, axis) in d.axes.get_ref().iter().enumerate() {
            let (var, bp) = bps.get(axis.as_str()).ok_or_else(|| {
                src.error_at(
                    &d.axes,
                    &format!("{field}.axes"),
                    format!("no breakpoint set named `{axis}` in [aero.breakpoints]"),
                )
            })?;
            axes.push(bp.clone());
            inputs[k] = *var;
        }
        let mut data = Vec::new();
        flatten_numbers(d.data.get_ref(), &mut data)
            .map_err(|p| src.error_at(&d.data, &format!("{field}.data"), p))?;
        let t = GriddedTable::new(name.clone(), axes, data)
            .map_err(|e| src.error_at(&d.data, &format!("{field}.data"), e.to_string()))?;
        tables.insert(name.as_str(), (t, inputs));
    }
    // Terms.
    let mut terms = Vec::new();
    for (i, term) in a.terms.iter().enumerate() {
        let t = term.get_ref();
        let field = format!("aero.terms[{i}] ({})", t.name);
        let coefficient =
            Coefficient::from_name(t.coefficient.get_ref(), force_axes).ok_or_else(|| {
                src.error_at(
                    &t.coefficient,
                    &format!("{field}.coefficient"),
                    format!(
                        "unknown coefficient `{}` for force_axes = \"{}\" (known: {})",
                        t.coefficient.get_ref(),
                        a.force_axes.get_ref(),
                        Coefficient::names(force_axes)
                    ),
                )
            })?;
        let scale = match &t.unit {
            None => 1.0,
            Some(u) => match unit_factor(u.get_ref(), Dimension::PerAngle) {
                Ok(f) => f,
                Err(_) if unit_factor(u.get_ref(), Dimension::None).is_ok() => 1.0,
                Err(p) => {
                    return Err(src
                        .error_at(u, &format!("{field}.unit"), format!("{p} or dimensionless"))
                        .into());
                }
            },
        };
        let value = match (&t.value, &t.table) {
            (Some(v), None) => {
                if !v.get_ref().is_finite() {
                    return Err(src
                        .error_at(v, &format!("{field}.value"), "value is not finite")
                        .into());
                }
                TermValue::Constant(v.get_ref() * scale)
            }
            (None, Some(name)) => {
                let (table, inputs) = tables.get(name.get_ref().as_str()).ok_or_else(|| {
                    src.error_at(
                        name,
                        &format!("{field}.table"),
                        format!("no table named `{}` in [aero.tables]", name.get_ref()),
                    )
                })?;
                let table = if scale == 1.0 {
                    table.clone()
                } else {
                    let data = table.data().iter().map(|v| v * scale).collect();
                    GriddedTable::new(table.name(), table.axes().to_vec(), data)
                        .map_err(|e| src.error_at(name, &field, e.to_string()))?
                };
                TermValue::Table {
                    table,
                    inputs: *inputs,
                }
            }
            _ => {
                return Err(src
                    .error_at(term, &field, "give exactly one of `value` and `table`")
                    .into());
            }
        };
        let mut factors = [None; MAX_FACTORS];
        let no_factors = Vec::new();
        let times = t.times.as_ref().map(|t| t.get_ref()).unwrap_or(&no_factors);
        if times.len() > MAX_FACTORS {
            return Err(src
                .error(
                    term.span(),
                    &format!("{field}.times"),
                    format!("at most {MAX_FACTORS} factors"),
                )
                .into());
        }
        for (k, name) in times.iter().enumerate() {
            let v = AeroVar::from_name(name).ok_or_else(|| {
                src.error(
                    t.times.as_ref().map(|t| t.span()).unwrap_or(term.span()),
                    &format!("{field}.times"),
                    format!("unknown variable `{name}` (known: {})", var_names()),
                )
            })?;
            factors[k] = Some(v);
        }
        let needs_span = factors
            .iter()
            .flatten()
            .any(|v| matches!(v, AeroVar::PHat | AeroVar::RHat | AeroVar::BetaDotHat))
            || coefficient == Coefficient::Cl
            || coefficient == Coefficient::Cn;
        let needs_chord = factors
            .iter()
            .flatten()
            .any(|v| matches!(v, AeroVar::QHat | AeroVar::AlphaDotHat))
            || coefficient == Coefficient::Cm;
        if needs_span && reference.span_m <= 0.0 {
            return Err(src
                .error_at(
                    term,
                    &field,
                    "this term needs reference.span (a positive length)",
                )
                .into());
        }
        if needs_chord && reference.chord_m <= 0.0 {
            return Err(src
                .error_at(
                    term,
                    &field,
                    "this term needs reference.chord (a positive length)",
                )
                .into());
        }
        terms.push(Term {
            coefficient,
            value,
            factors,
            label: t.name.clone(),
        });
    }
    Ok(TableAero::new(force_axes, terms))
}

fn var_names() -> String {
    AeroVar::ALL
        .iter()
        .map(|v| v.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Flattens a number or nested arrays of numbers (rows of a table) in order.
fn flatten_numbers(v: &toml::Value, out: &mut Vec<f64>) -> Result<(), String> {
    match v {
        toml::Value::Float(x) => out.push(*x),
        toml::Value::Integer(i) => out.push(*i as f64),
        toml::Value::Array(a) => {
            for x in a {
                flatten_numbers(x, out)?;
            }
        }
        other => {
            return Err(format!(
                "expected numbers (or arrays of numbers), found a {}",
                other.type_str()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
format = "aerofed-vehicle-1"
[vehicle]
name = "test"
[mass]
mass = { value = 1.0, unit = "kg" }
ixx = { value = 1.0, unit = "kg*m2" }
iyy = { value = 1.0, unit = "kg*m2" }
izz = { value = 1.0, unit = "kg*m2" }
[reference]
area = { value = 2.0, unit = "m2" }
span = { value = 1.0, unit = "m" }
chord = { value = 1.0, unit = "m" }
[aero]
force_axes = "wind"
[aero.breakpoints.alpha]
variable = "alpha"
unit = "deg"
values = [0.0, 10.0]
[aero.tables.CL_alpha]
axes = ["alpha"]
data = [0.1, 1.0]
[[aero.terms]]
name = "CL basic"
coefficient = "CL"
table = "CL_alpha"
[[aero.terms]]
name = "Cm_q"
coefficient = "Cm"
value = -10.0
times = ["q_hat"]
"#;

    fn load(text: &str) -> Result<VehicleModel, InputError> {
        parse_vehicle(&SourceFile::from_text("v.toml", text))
    }

    #[test]
    fn a_good_file_loads_in_si() {
        let v = load(GOOD).unwrap();
        let AeroModel::Table(a) = &v.aero else {
            panic!()
        };
        assert_eq!(a.terms().len(), 2);
        let mut vars = crate::aero::AeroVars::default();
        vars.set(AeroVar::Alpha, 5f64.to_radians());
        assert!((a.evaluate(&vars).force[2] - 0.55).abs() < 1e-12);
    }

    /// What a vehicle's aerodynamics read is found at load, for the step to leave out
    /// the rest.
    #[test]
    fn what_the_aerodynamics_read_is_known_at_load() {
        let v = load(GOOD).unwrap();
        assert!(v.aero_forces_needed && v.flow_angles_needed);
        assert!(!v.mach_needed && !v.height_over_span_needed && !v.flow_rates_needed);
        let moments_only = GOOD.replace(
            "coefficient = \"CL\"\ntable = \"CL_alpha\"",
            "coefficient = \"Cm\"\ntable = \"CL_alpha\"",
        );
        let v = load(&moments_only).unwrap();
        assert!(!v.aero_forces_needed && v.flow_angles_needed);
        let with_mach = GOOD.replace("times = [\"q_hat\"]", "times = [\"q_hat\", \"mach\"]");
        assert!(load(&with_mach).unwrap().mach_needed);
        let with_height = GOOD.replace("times = [\"q_hat\"]", "times = [\"h_agl_over_span\"]");
        assert!(load(&with_height).unwrap().height_over_span_needed);
    }

    fn err(text: &str) -> String {
        load(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_files_name_file_line_field_and_problem() {
        let e = err(&GOOD.replace("name = \"test\"", "name = \"test\"\ncolour = \"red\""));
        assert!(
            e.contains("v.toml") && e.contains("unknown field `colour`"),
            "{e}"
        );
        let e = err(&GOOD.replace("ixx = { value = 1.0, unit = \"kg*m2\" }\n", ""));
        assert!(e.contains("missing field `ixx`"), "{e}");
        let e = err(&GOOD.replace(
            "area = { value = 2.0, unit = \"m2\" }",
            "area = { value = 2.0, unit = \"m\" }",
        ));
        assert!(
            e.contains("v.toml:11: reference.area: unit `m` is a length, expected an area"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0.0, 10.0]", "[10.0, 0.0]"));
        assert!(
            e.contains("aero.breakpoints.alpha.values") && e.contains("not strictly increasing"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0.1, 1.0]", "[0.1, 1.0, 2.0]"));
        assert!(
            e.contains("aero.tables.CL_alpha.data") && e.contains("3 data values"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0.1, 1.0]", "[0.1, nan]"));
        assert!(
            e.contains("aero.tables.CL_alpha.data") && e.contains("not finite"),
            "{e}"
        );
        let e = err(&GOOD.replace("value = 1.0, unit = \"kg\"", "value = nan, unit = \"kg\""));
        assert!(e.contains("mass.mass: value is not finite"), "{e}");
        let e = err(&GOOD.replace("unit = \"deg\"", "unit = \"m\""));
        assert!(
            e.contains("aero.breakpoints.alpha.unit") && e.contains("expected an angle"),
            "{e}"
        );
        let e = err(&GOOD.replace("\"q_hat\"", "\"q_bar\""));
        assert!(e.contains("unknown variable `q_bar`"), "{e}");
        let e = err(&GOOD.replace("table = \"CL_alpha\"", "table = \"CL_alfa\""));
        assert!(e.contains("no table named `CL_alfa`"), "{e}");
        let e = err(&GOOD.replace("aerofed-vehicle-1", "aerofed-vehicle-9"));
        assert!(e.contains("v.toml:2: format"), "{e}");
    }
}
