//! The P68B vehicle file (`tables/p68b/aircraft.toml`) loads with the current loader and its
//! build-up gives the figures its README states (tables/p68b/tools/performance_check.py does
//! the performance side in Python from the same file).

use aerofed::aero::{AeroVar, AeroVars};
use aerofed::aircraft::AeroModel;
use aerofed::aircraft::file::load_vehicle;
use std::path::Path;

fn p68b() -> aerofed::aero::TableAero {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tables/p68b/aircraft.toml");
    let v = load_vehicle(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v.name, "p68b");
    assert!((v.mass.mass_kg - 1960.0).abs() < 1e-9);
    assert!((v.reference.area_m2 - 18.6).abs() < 1e-12);
    match v.aero {
        AeroModel::Table(t) => t,
        _ => panic!("the P68B has table aerodynamics"),
    }
}

fn at(alpha_deg: f64, elevator_deg: f64, flap_deg: f64) -> AeroVars {
    let mut v = AeroVars::default();
    v.set(AeroVar::Alpha, alpha_deg.to_radians());
    v.set(AeroVar::Elevator, elevator_deg.to_radians());
    v.set(AeroVar::Flap, flap_deg.to_radians());
    v.set(AeroVar::HeightAglOverSpan, 10.0);
    v
}

#[test]
fn p68b_file_loads_and_is_finite_everywhere() {
    let aero = p68b();
    for a in (-180..=180).step_by(3) {
        for b in (-90..=90).step_by(15) {
            for f in [0.0, 10.0, 35.0] {
                let mut v = at(a as f64, -5.0, f);
                v.set(AeroVar::Beta, (b as f64).to_radians());
                v.set(AeroVar::AbsBeta, (b as f64).to_radians().abs());
                v.set(AeroVar::PHat, 0.05);
                v.set(AeroVar::RHat, -0.05);
                v.set(AeroVar::QHat, 0.01);
                let c = aero.evaluate(&v);
                assert!(c.force.iter().chain(c.moment.iter()).all(|x| x.is_finite()));
            }
        }
    }
}

#[test]
fn p68b_lift_stall_and_stability() {
    let aero = p68b();
    let cl = |a: f64, f: f64| aero.evaluate(&at(a, 0.0, f)).force[2];
    // Lift slope ~5.2 /rad, CL(0) ~0.28, clean CLmax ~1.5-1.6 near 18 deg, flaps add lift.
    let slope = (cl(4.0, 0.0) - cl(0.0, 0.0)) / 4f64.to_radians();
    assert!((4.8..5.6).contains(&slope), "CLalpha {slope}");
    let clmax = (0..30).map(|a| cl(a as f64, 0.0)).fold(f64::MIN, f64::max);
    assert!((1.5..1.7).contains(&clmax), "CLmax {clmax}");
    assert!(cl(25.0, 0.0) > 0.75 * clmax, "gentle post-stall");
    assert!(cl(5.0, 35.0) - cl(5.0, 0.0) > 0.5);
    // Static stability about the MRC (the CG is 5 % MAC ahead of it): Cm_alpha < 0,
    // Cn_beta > 0, Cl_beta < 0.
    let cm = |a: f64| aero.evaluate(&at(a, 0.0, 0.0)).moment[1];
    assert!(cm(6.0) < cm(0.0) && cm(0.0) < cm(-6.0));
    let mut v = at(3.0, 0.0, 0.0);
    v.set(AeroVar::Beta, 5f64.to_radians());
    v.set(AeroVar::AbsBeta, 5f64.to_radians());
    let c = aero.evaluate(&v);
    assert!(
        c.moment[2] > 0.0 && c.moment[0] < 0.0 && c.force[1] < 0.0,
        "{c:?}"
    );
    // Stabilator: trailing edge up (negative) pitches nose up.
    assert!(aero.evaluate(&at(3.0, -10.0, 0.0)).moment[1] > cm(3.0) + 0.3);
}

/// The planned evaluation (shared locates) equals term-by-term evaluation everywhere.
#[test]
fn planned_evaluation_equals_term_by_term() {
    let aero = p68b();
    for a in (-180..=180).step_by(7) {
        for f in [0.0, 12.0, 35.0] {
            let mut v = at(a as f64, -3.0, f);
            v.set(AeroVar::Beta, 0.1);
            v.set(AeroVar::AbsBeta, 0.1);
            v.set(AeroVar::QHat, 0.01);
            v.set(AeroVar::Aileron, 0.05);
            let planned = aero.evaluate(&v);
            let mut sum = [0.0; 6];
            for t in aero.terms() {
                sum[t.coefficient as usize] += t.evaluate(&v);
            }
            for k in 0..3 {
                assert_eq!(planned.force[k], sum[k], "alpha {a} flap {f} force {k}");
                assert_eq!(
                    planned.moment[k],
                    sum[3 + k],
                    "alpha {a} flap {f} moment {k}"
                );
            }
        }
    }
}
