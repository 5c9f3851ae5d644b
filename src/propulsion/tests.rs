//! Tests of the engine, propeller, governor and installation, against independent
//! figures where there are some. The engine and propeller here are **representative**
//! of the 200 hp / 72 in two-blade class (not P68B data): see `fixtures`.

use super::bemt::{Airfoil, BladeGeometry};
use super::piston::charge_temperature_factor;
use super::*;
use crate::environment::Us1976;
use crate::tables::{Breakpoints, GriddedTable};
use crate::units::{M3_PER_IN3, PA_PER_INHG, RADPS_PER_RPM, W_PER_HP};
use nalgebra::Vector3;
use std::sync::{Arc, OnceLock};

/// Representative fixtures, each figure with where it comes from.
pub(crate) mod fixtures {
    use super::*;

    /// Lycoming IO-360-A series: 361 in³, 200 hp at 2700 rpm (type certificate data
    /// sheet E-286 class figures, also in the reference README).
    pub const DISPLACEMENT_IN3: f64 = 361.0;
    pub const RATED_RPM: f64 = 2700.0;
    pub const RATED_HP: f64 = 200.0;
    /// Full-throttle MAP at rated speed at sea level (~1 inHg intake loss) and idle MAP:
    /// typical of normally aspirated Lycomings (assumed).
    pub const FULL_THROTTLE_MAP_INHG: f64 = 28.8;
    pub const IDLE_RPM: f64 = 600.0;
    pub const IDLE_MAP_INHG: f64 = 11.0;
    /// Friction mean effective pressure, bar, Barnes-Moss correlation for four-stroke SI
    /// engines (Heywood 1988, ch. 13): 0.97 + 0.15 (N/1000) + 0.05 (N/1000)².
    pub fn fmep_bar(rpm: f64) -> f64 {
        let k = rpm / 1000.0;
        0.97 + 0.15 * k + 0.05 * k * k
    }

    /// A sea-level power map built from the mean-value model itself: gross imep
    /// proportional to MAP (constant volumetric and indicated efficiency), minus pumping
    /// and Barnes-Moss friction, scaled so that the rated point gives exactly 200 hp.
    pub fn engine() -> PistonEngine {
        let vd = DISPLACEMENT_IN3 * M3_PER_IN3;
        let p0 = crate::environment::atmosphere::P0_PA;
        let rated = RATED_RPM * RADPS_PER_RPM;
        let throttle = ThrottleModel::from_calibration(
            rated,
            FULL_THROTTLE_MAP_INHG * PA_PER_INHG / p0,
            IDLE_RPM * RADPS_PER_RPM,
            IDLE_MAP_INHG * PA_PER_INHG / p0,
        )
        .unwrap();
        let map_full = FULL_THROTTLE_MAP_INHG * PA_PER_INHG;
        let k_rated = vd * rated / (4.0 * std::f64::consts::PI);
        let bmep = RATED_HP * W_PER_HP / k_rated;
        let c = (bmep + fmep_bar(RATED_RPM) * 1e5 + (p0 - map_full)) / map_full;
        let rpms = [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2400.0, 2700.0, 3000.0];
        let maps = [2.0, 6.0, 10.0, 14.0, 18.0, 22.0, 26.0, 30.0, 34.0];
        let mut data = Vec::new();
        for &n in &rpms {
            for &m in &maps {
                let map = m * PA_PER_INHG;
                let w = n * RADPS_PER_RPM;
                let k = vd * w / (4.0 * std::f64::consts::PI);
                data.push((c * map - (p0 - map) - fmep_bar(n) * 1e5) * k);
            }
        }
        let speed = Arc::new(
            Breakpoints::new("speed", rpms.iter().map(|r| r * RADPS_PER_RPM).collect()).unwrap(),
        );
        let mapax = Arc::new(
            Breakpoints::new("map", maps.iter().map(|m| m * PA_PER_INHG).collect()).unwrap(),
        );
        let power_map = GriddedTable::new("power", vec![speed, mapax], data).unwrap();
        let frpm = [0.0, 1000.0, 2000.0, 3000.0, 4000.0];
        let fax = Arc::new(
            Breakpoints::new("speed", frpm.iter().map(|r| r * RADPS_PER_RPM).collect()).unwrap(),
        );
        let friction = GriddedTable::new(
            "fmep",
            vec![fax],
            frpm.iter().map(|&r| fmep_bar(r) * 1e5).collect(),
        )
        .unwrap();
        // 0.50 lb/(hp h) at full power, best-power mixture (typical); crankshaft and
        // accessories 0.3 kg m² (assumed).
        PistonEngine::new(
            vd,
            rated,
            throttle,
            power_map,
            friction,
            0.50 * crate::units::KGPJ_PER_LB_PER_HPH,
            0.3,
        )
        .unwrap()
    }

    /// Advance ratios and blade angles of the estimated tables.
    pub fn j_axis() -> Vec<f64> {
        let mut j: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
        j.extend([
            2.25, 2.5, 2.75, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0, 40.0,
        ]);
        j
    }
    pub fn beta_axis_deg() -> Vec<f64> {
        let mut b: Vec<f64> = (0..=20).map(|i| 10.0 + 2.0 * i as f64).collect();
        b.extend([55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 84.0, 88.0]);
        b
    }

    /// CT/CP tables estimated by BEMT for a representative 72 in two-blade blade
    /// (computed once).
    pub fn prop_tables() -> &'static (GriddedTable, GriddedTable) {
        static T: OnceLock<(GriddedTable, GriddedTable)> = OnceLock::new();
        T.get_or_init(|| {
            let b: Vec<f64> = beta_axis_deg().iter().map(|d| d.to_radians()).collect();
            bemt::tables(
                &BladeGeometry::representative_two_blade(),
                &Airfoil::clark_y_like(),
                &j_axis(),
                &b,
            )
            .unwrap()
        })
    }

    /// 72 in (1.829 m, the FAST-GA estimate for the P68), two blades, 1.6 kg m²
    /// (scaled from the C310's 84 in propeller, 1.8 slug ft² = 2.44 kg m², by D^2.7).
    pub fn propeller() -> Propeller {
        let (ct, cp) = prop_tables().clone();
        Propeller::new(72.0 * 0.0254, 2, 1.6, ct, cp).unwrap()
    }

    /// Governor: 2100-2700 rpm range, fine stop 16°, coarse 45°, feather 84° (at
    /// 0.75 R); gains chosen for a ~1 s speed response (see the governor test).
    pub fn governor() -> Governor {
        Governor {
            min_speed_radps: 2100.0 * RADPS_PER_RPM,
            max_speed_radps: 2700.0 * RADPS_PER_RPM,
            kp_s: 0.006,
            ki: 0.012,
            actuator_time_constant_s: 0.1,
            max_rate_radps: 10f64.to_radians(),
            fine_stop_rad: 16f64.to_radians(),
            coarse_stop_rad: 45f64.to_radians(),
            feather_rad: 84f64.to_radians(),
            feather_rate_radps: 15f64.to_radians(),
        }
    }

    pub fn model() -> PropulsionModel {
        PropulsionModel {
            engine: engine(),
            propeller: propeller(),
            governor: governor(),
        }
    }
}

use fixtures::*;

fn sl() -> crate::environment::AirState {
    Us1976::standard().at_geometric(0.0)
}

const FT: f64 = crate::units::M_PER_FT;

fn inputs(throttle: f64, lever: f64, v: f64, alt_m: f64) -> EngineInputs {
    EngineInputs {
        throttle,
        prop_lever: lever,
        running: true,
        feather: false,
        air: Us1976::standard().at_geometric(alt_m),
        v_axial_mps: v,
    }
}

fn rpm(omega: f64) -> f64 {
    omega / RADPS_PER_RPM
}

/// RK4 with the crate's integrator, `n` steps of `h` at fixed inputs.
fn run(m: &PropulsionModel, inp: &EngineInputs, x: EngineState, h: f64, n: usize) -> EngineState {
    let mut x = x;
    for i in 0..n {
        x = crate::dynamics::Integrator::Rk4
            .step(&x, i as f64 * h, h, |_, _, s: &EngineState| {
                derivative(m, inp, s).0
            })
            .0;
    }
    x
}

#[test]
fn rated_power_fuel_flow_and_manifold_pressure_at_sea_level() {
    let e = engine();
    let air = sl();
    let o = e.evaluate(1.0, true, RATED_RPM * RADPS_PER_RPM, &air);
    let hp = o.torque_nm * RATED_RPM * RADPS_PER_RPM / W_PER_HP;
    assert!((hp - RATED_HP).abs() < 0.5, "{hp} hp");
    assert!((e.rated_power_w() / W_PER_HP - RATED_HP).abs() < 0.5);
    assert!((o.manifold_pressure_pa / PA_PER_INHG - FULL_THROTTLE_MAP_INHG).abs() < 1e-6);
    // 0.50 lb/(hp h) x 200 hp = 100 lb/h.
    let lb_per_h = o.fuel_flow_kgps * 3600.0 / crate::units::KG_PER_LBM;
    assert!((lb_per_h - 100.0).abs() < 0.5, "{lb_per_h} lb/h");
    // Closed throttle at idle: the calibration point.
    let idle = e.evaluate(0.0, true, IDLE_RPM * RADPS_PER_RPM, &air);
    assert!((idle.manifold_pressure_pa / PA_PER_INHG - IDLE_MAP_INHG).abs() < 1e-6);
    // Still burning fuel at idle (indicated, not brake, specific consumption).
    assert!(idle.fuel_flow_kgps > 0.0);
}

#[test]
fn manifold_pressure_lapse_throttle_and_stopped_engine() {
    let e = engine();
    let w = RATED_RPM * RADPS_PER_RPM;
    // Pilots' rule: full-throttle MAP falls about 1 inHg per 1000 ft.
    for alt_ft in [2000.0, 5000.0, 8000.0] {
        let air = Us1976::standard().at_geometric(alt_ft * FT);
        let map = e.throttle.manifold_pressure_pa(1.0, w, &air) / PA_PER_INHG;
        let rule = FULL_THROTTLE_MAP_INHG - alt_ft / 1000.0;
        assert!(
            (map - rule).abs() < 0.8,
            "{alt_ft} ft: {map} inHg vs {rule}"
        );
    }
    // Monotonic in throttle; ambient when stopped, whatever the throttle.
    let air = sl();
    let mut last = 0.0;
    for i in 0..=10 {
        let m = e
            .throttle
            .manifold_pressure_pa(i as f64 / 10.0, 2400.0 * RADPS_PER_RPM, &air);
        assert!(m > last);
        last = m;
    }
    for t in [0.0, 0.5, 1.0] {
        assert_eq!(
            e.throttle.manifold_pressure_pa(t, 0.0, &air),
            air.pressure_pa
        );
    }
    // More throttle loss at higher speed for the same lever.
    let lo = e
        .throttle
        .manifold_pressure_pa(0.3, 1500.0 * RADPS_PER_RPM, &air);
    let hi = e
        .throttle
        .manifold_pressure_pa(0.3, 2700.0 * RADPS_PER_RPM, &air);
    assert!(lo > hi);
}

#[test]
fn full_throttle_power_lapse_follows_gagg_farrar() {
    // Gagg & Farrar (1934) via Lowry (1999): P/P0 = (sigma - 0.12) / 0.88.
    let e = engine();
    let w = RATED_RPM * RADPS_PER_RPM;
    let p0 = e.evaluate(1.0, true, w, &sl()).torque_nm * w;
    for alt_ft in [2500.0, 5000.0, 7500.0, 10_000.0, 12_500.0] {
        let air = Us1976::standard().at_geometric(alt_ft * FT);
        let sigma = air.density_kgm3 / sl().density_kgm3;
        let gf = (sigma - 0.12) / 0.88;
        let ratio = e.evaluate(1.0, true, w, &air).torque_nm * w / p0;
        println!("{alt_ft} ft: full-throttle power ratio {ratio:.3}, Gagg-Farrar {gf:.3}");
        assert!(
            (ratio - gf).abs() < 0.02,
            "{alt_ft} ft: model {ratio:.3}, Gagg-Farrar {gf:.3}"
        );
    }
    // A hot day: Lycoming's chart correction is about 1 % of the power per 10 °F above
    // the standard temperature (at the same manifold pressure).
    for alt_ft in [0.0, 6000.0] {
        let std = Us1976::standard().at_geometric(alt_ft * FT);
        let hot = Us1976::with_offsets(20.0 / 1.8, 101_325.0).at_geometric(alt_ft * FT);
        let map = e.throttle.manifold_pressure_pa(1.0, w, &std);
        let g_std = charge_temperature_factor(&std);
        let g_hot = charge_temperature_factor(&hot);
        assert!(
            ((g_std - g_hot) / g_std - 0.02).abs() < 0.002,
            "{alt_ft}: {g_std} {g_hot}"
        );
        assert!(map > 0.0);
    }
}

#[test]
fn a_failed_engine_absorbs_its_friction_and_pumping_power() {
    let e = engine();
    let air = sl();
    let w = RATED_RPM * RADPS_PER_RPM;
    let o = e.evaluate(1.0, false, w, &air);
    assert!(o.torque_nm < 0.0 && o.fuel_flow_kgps == 0.0 && o.gross_power_w == 0.0);
    let friction_hp = -o.torque_nm * w / W_PER_HP;
    // Gagg-Farrar's constant says friction is 0.12/0.88 of the brake power at sea level
    // (27 hp for 200 hp); Barnes-Moss friction gives 31 hp: two independent figures.
    assert!(
        (friction_hp - 0.12 / 0.88 * RATED_HP).abs() < 6.0,
        "{friction_hp} hp"
    );
    // Closed throttle adds pumping loss.
    assert!(e.evaluate(0.0, false, w, &air).torque_nm < o.torque_nm);
    // Nothing at rest, and smooth through zero.
    assert_eq!(e.evaluate(1.0, false, 0.0, &air).torque_nm, 0.0);
    let small = e.evaluate(1.0, false, 1e-3, &air).torque_nm;
    assert!(small < 0.0 && small > -1.0);
}

#[test]
fn static_thrust_is_of_the_200_hp_class() {
    let m = model();
    let inp = inputs(1.0, 1.0, 0.0, 0.0);
    let x = settle(
        &m,
        &inp,
        &EngineState::new(2500.0 * RADPS_PER_RPM, 13f64.to_radians()),
        0.01,
        20.0,
    );
    let (d, o) = derivative(&m, &inp, &x);
    assert!(d.d_omega_radps2.abs() < 1e-6);
    assert!((o.rpm() - 2700.0).abs() < 5.0, "{} rpm", o.rpm());
    // Momentum theory: T = (2 rho A)^(1/3) (FM P)^(2/3), with the figure of merit of
    // aircraft propellers at static between 0.5 and 0.7 (McCormick 1995, ch. 6; a
    // helicopter rotor reaches ~0.75). For 200 hp on 72 in that is 3.3 to 4.2 kN; the
    // brief's class figure is 3.3-3.8 kN.
    let rho = sl().density_kgm3;
    let area = std::f64::consts::PI * (0.5 * m.propeller.diameter_m).powi(2);
    let t = |fm: f64| (2.0 * rho * area).cbrt() * (fm * o.engine_power_w).powf(2.0 / 3.0);
    println!(
        "static: {:.0} N at {:.0} rpm, blade {:.1} deg (FM 0.5: {:.0} N, 0.7: {:.0} N)",
        o.thrust_n,
        o.rpm(),
        o.blade_angle_rad.to_degrees(),
        t(0.5),
        t(0.7)
    );
    assert!(
        o.thrust_n > t(0.5) && o.thrust_n < t(0.7),
        "{} N",
        o.thrust_n
    );
    assert!(o.thrust_n > 3300.0 && o.thrust_n < 4200.0);
}

#[test]
fn cruise_thrust_and_efficiency_are_plausible() {
    let m = model();
    // 65 % power cruise at 6000 ft, 2500 rpm, 150 kt TAS.
    let v = 150.0 * crate::units::MPS_PER_KT;
    let mut inp = inputs(1.0, 2.0 / 3.0, v, 6000.0 * FT);
    let x0 = EngineState::new(2500.0 * RADPS_PER_RPM, 30f64.to_radians());
    // Find the throttle for 130 hp (bisection on the settled power).
    let (mut lo, mut hi) = (0.05, 1.0);
    let mut x = x0;
    for _ in 0..30 {
        inp.throttle = 0.5 * (lo + hi);
        x = settle(&m, &inp, &x0, 0.01, 15.0);
        let p = derivative(&m, &inp, &x).1.engine_power_w / W_PER_HP;
        if p > 130.0 {
            hi = inp.throttle
        } else {
            lo = inp.throttle
        }
    }
    let o = derivative(&m, &inp, &x).1;
    assert!((o.rpm() - 2500.0).abs() < 3.0, "{}", o.rpm());
    assert!((o.engine_power_w / W_PER_HP - 130.0).abs() < 0.5);
    let eta = o.thrust_n * v / o.engine_power_w;
    println!(
        "cruise: {:.0} N, eta {eta:.3}, J {:.3}, blade {:.1} deg, MAP {:.1} inHg, throttle {:.3}, fuel {:.1} lb/h",
        o.thrust_n,
        o.advance_ratio,
        o.blade_angle_rad.to_degrees(),
        o.manifold_pressure_pa / PA_PER_INHG,
        inp.throttle,
        o.fuel_flow_kgps * 3600.0 / crate::units::KG_PER_LBM
    );
    assert!((eta - o.efficiency()).abs() < 1e-9);
    // Propellers of this class cruise at 0.80-0.87 (NACA Report 640 peak values).
    assert!(eta > 0.80 && eta < 0.90, "eta {eta}");
    // So the thrust is eta P / V: 1.00-1.13 kN for 130 hp (96.9 kW) at 150 kt.
    assert!(
        o.thrust_n > 1000.0 && o.thrust_n < 1130.0,
        "{} N",
        o.thrust_n
    );
    // Part throttle: below the full-throttle MAP at 6000 ft (~22.8 inHg).
    assert!(o.manifold_pressure_pa / PA_PER_INHG < 22.5);
}

#[test]
fn efficiency_peaks_plausibly_and_stays_below_the_froude_limit() {
    let p = propeller();
    let (mut best, mut best_cruise): (f64, f64) = (0.0, 0.0);
    for i in 1..=25 {
        let j = i as f64 * 0.1;
        for b in (14..=50).map(|b| (b as f64).to_radians()) {
            let (ct, cp) = p.coefficients(j, b);
            if ct > 0.0 && cp > 0.0 {
                let eta = j * ct / cp;
                // Actuator-disk (Froude) efficiency at the same loading.
                let ideal = 2.0 / (1.0 + (1.0 + 8.0 * ct / (std::f64::consts::PI * j * j)).sqrt());
                assert!(eta < ideal, "J {j} beta {b}: {eta} >= {ideal}");
                best = best.max(eta);
                // P68B cruise: 150-165 kt at 2300-2700 rpm is J = 0.9-1.3.
                if (0.9..=1.3).contains(&j) {
                    best_cruise = best_cruise.max(eta);
                }
            }
        }
    }
    // Peak efficiencies of two-blade Clark-Y propellers in NACA Report 640 (Hartman &
    // Biermann, 1938) are 0.85-0.87; this incompressible BEMT estimate runs a little
    // high, more so at high advance ratio.
    println!("peak eta: {best:.3} overall, {best_cruise:.3} at cruise J");
    assert!(
        best_cruise > 0.80 && best_cruise < 0.89,
        "cruise peak eta {best_cruise}"
    );
    assert!(best < 0.92, "peak eta {best}");
}

#[test]
fn the_governor_holds_rpm_across_an_airspeed_sweep() {
    let m = model();
    let mut inp = inputs(1.0, 1.0, 0.0, 0.0);
    let mut x = settle(
        &m,
        &inp,
        &EngineState::new(2600.0 * RADPS_PER_RPM, 15f64.to_radians()),
        0.01,
        10.0,
    );
    let h = 0.01;
    let mut worst: f64 = 0.0;
    let mut governing_from = f64::NAN;
    let fine = m.governor.fine_stop_rad;
    // 0 to 90 m/s in 60 s, then hold. At low speed the blades sit on the fine stop and
    // the engine cannot reach the set speed (as in a real take-off roll); once they lift
    // off the stop the governor must hold the speed.
    for i in 0..8000 {
        inp.v_axial_mps = (i as f64 * h * 1.5).min(90.0);
        x = run(&m, &inp, x, h, 1);
        if x.blade_angle_rad > fine + 0.5f64.to_radians() {
            if governing_from.is_nan() {
                governing_from = inp.v_axial_mps;
            } else if inp.v_axial_mps > governing_from + 3.0 {
                worst = worst.max((rpm(x.omega_radps) - 2700.0).abs());
            }
        }
    }
    println!("governing from {governing_from:.1} m/s, worst error {worst:.2} rpm");
    assert!(governing_from < 40.0, "governing from {governing_from} m/s");
    assert!(worst < 5.0, "worst error {worst} rpm");
    // Lever back to 2400 rpm: settles within 3 s with a small overshoot.
    inp.prop_lever = 0.5;
    let mut min_rpm: f64 = 1e9;
    for _ in 0..300 {
        x = run(&m, &inp, x, h, 1);
        min_rpm = min_rpm.min(rpm(x.omega_radps));
    }
    assert!(
        (rpm(x.omega_radps) - 2400.0).abs() < 5.0,
        "{}",
        rpm(x.omega_radps)
    );
    println!(
        "lever to 2400 rpm: minimum {min_rpm:.1} rpm, after 3 s {:.1} rpm",
        rpm(x.omega_radps)
    );
    assert!(min_rpm > 2350.0, "undershoot to {min_rpm}");
    // Also with the crate's Euler integrator at a coarse step the loop stays stable.
    let mut y = x;
    for i in 0..1000 {
        y = crate::dynamics::Integrator::Euler
            .step(&y, i as f64 * 0.02, 0.02, |_, _, s: &EngineState| {
                derivative(&m, &inp, s).0
            })
            .0;
    }
    assert!((rpm(y.omega_radps) - 2400.0).abs() < 5.0);
}

#[test]
fn feathering_stops_the_propeller_and_leaves_little_drag() {
    let m = model();
    let v = 60.0;
    let mut inp = inputs(1.0, 1.0, v, 1000.0);
    let x = settle(
        &m,
        &inp,
        &EngineState::new(2700.0 * RADPS_PER_RPM, 20f64.to_radians()),
        0.01,
        10.0,
    );
    // Engine fails and is feathered.
    inp.running = false;
    inp.feather = true;
    let x = run(&m, &inp, x, 0.01, 3000);
    let (_, o) = derivative(&m, &inp, &x);
    assert!((o.blade_angle_rad - m.governor.feather_rad).abs() < 1e-3);
    assert!(o.rpm() < 20.0, "{} rpm", o.rpm());
    assert!(o.thrust_n.abs() < 50.0, "feathered drag {} N", o.thrust_n);
    assert!(x.is_finite());
}

#[test]
fn a_failed_unfeathered_engine_windmills_with_much_more_drag() {
    let m = model();
    let v = 60.0;
    let mut inp = inputs(1.0, 1.0, v, 1000.0);
    let x0 = settle(
        &m,
        &inp,
        &EngineState::new(2700.0 * RADPS_PER_RPM, 20f64.to_radians()),
        0.01,
        10.0,
    );
    inp.running = false;
    let x = run(&m, &inp, x0, 0.01, 3000);
    let (d, o) = derivative(&m, &inp, &x);
    assert!(d.d_omega_radps2.abs() < 1e-3);
    // The governor has driven the blades to the fine stop trying to hold 2700 rpm.
    assert!((o.blade_angle_rad - m.governor.fine_stop_rad).abs() < 1e-3);
    assert!(
        o.rpm() > 800.0 && o.rpm() < 2600.0,
        "windmilling at {} rpm",
        o.rpm()
    );
    assert!(o.propeller_torque_nm < 0.0 && o.engine_torque_nm < 0.0);
    let windmill_drag = -o.thrust_n;
    inp.feather = true;
    let xf = run(&m, &inp, x0, 0.01, 3000);
    let feathered_drag = -derivative(&m, &inp, &xf).1.thrust_n;
    println!(
        "60 m/s, engine failed: windmilling {:.0} rpm, drag {windmill_drag:.0} N; feathered drag {feathered_drag:.1} N",
        o.rpm()
    );
    assert!(
        windmill_drag > 100.0 && windmill_drag > 5.0 * feathered_drag.abs(),
        "windmilling {windmill_drag} N, feathered {feathered_drag} N"
    );
}

#[test]
fn installed_loads_one_engine_out_yaws_and_rolls() {
    let cg = Vector3::new(2.0, 0.0, 0.5);
    let left = EngineInstallation {
        name: "left".into(),
        position_m: Vector3::new(1.0, -1.8, 0.3),
        thrust_axis_body: Vector3::x(),
        rotation: Rotation::Clockwise,
    };
    let right = EngineInstallation {
        name: "right".into(),
        position_m: Vector3::new(1.0, 1.8, 0.3),
        ..left.clone()
    };
    let live = EngineOutputs {
        thrust_n: 3000.0,
        engine_torque_nm: 500.0,
        spin_momentum_kgm2ps: 500.0,
        ..Default::default()
    };
    let dead = EngineOutputs {
        thrust_n: -300.0,
        engine_torque_nm: -40.0,
        spin_momentum_kgm2ps: 200.0,
        ..Default::default()
    };
    let l = installed_forces(&left, &dead, &cg);
    let r = installed_forces(&right, &live, &cg);
    let n = l.m_body_nm.z + r.m_body_nm.z;
    // Left engine out: yaws left (negative N, nose towards the dead engine).
    assert!((n - (-(1.8 * 3300.0))).abs() < 1e-9, "{n}");
    // A clockwise (seen from behind) engine's torque reaction rolls left: L = -Q.
    assert!((r.m_body_nm.x - (-500.0)).abs() < 1e-9);
    // Thrust above the CG pitches nose down: M = dz * T with dz = -0.2 m above.
    assert!((r.m_body_nm.y - (0.3 - 0.5) * 3000.0).abs() < 1e-9);
    assert_eq!(r.f_body_n, Vector3::new(3000.0, 0.0, 0.0));
    assert_eq!(r.h_body_kgm2ps, Vector3::new(500.0, 0.0, 0.0));
    let ccw = EngineInstallation {
        rotation: Rotation::CounterClockwise,
        ..right.clone()
    };
    let c = installed_forces(&ccw, &live, &cg);
    assert!((c.m_body_nm.x - 500.0).abs() < 1e-9);
    assert_eq!(c.h_body_kgm2ps, Vector3::new(-500.0, 0.0, 0.0));
    // Axial airspeed includes the rotation of the hub about the CG.
    let va = right.axial_airspeed_mps(
        &Vector3::new(50.0, 0.0, 0.0),
        &Vector3::new(0.0, 0.0, 0.1),
        &cg,
    );
    assert!((va - (50.0 - 0.1 * 1.8)).abs() < 1e-12);
}

#[test]
fn no_nan_at_rest_or_stopped() {
    let m = model();
    for (running, w, v, feather) in [
        (true, 0.0, 0.0, false),
        (false, 0.0, 0.0, false),
        (false, 0.0, 60.0, true),
        (true, 0.0, 60.0, false),
        (false, -1.0, 30.0, false),
        (true, 1e-12, 1e-12, true),
    ] {
        let mut inp = inputs(0.5, 0.5, v, 0.0);
        inp.running = running;
        inp.feather = feather;
        let (d, o) = derivative(&m, &inp, &EngineState::new(w, 0.3));
        assert!(d.d_omega_radps2.is_finite() && d.d_blade_angle_radps.is_finite());
        for x in [
            o.thrust_n,
            o.engine_torque_nm,
            o.propeller_torque_nm,
            o.advance_ratio,
            o.efficiency(),
            o.fuel_flow_kgps,
            o.manifold_pressure_pa,
        ] {
            assert!(x.is_finite(), "{o:?}");
        }
    }
}

#[test]
fn bemt_static_point_has_no_singularity() {
    // At J = 0 the residual form has no division by V: tiny J and zero agree.
    let b = BladeGeometry::representative_two_blade();
    let a = Airfoil::clark_y_like();
    let (t0, p0) = bemt::coefficients(&b, &a, 0.0, 0.35);
    let (t1, p1) = bemt::coefficients(&b, &a, 1e-6, 0.35);
    assert!((t0 - t1).abs() < 1e-5 && (p0 - p1).abs() < 1e-5);
    assert!(t0 > 0.0 && p0 > 0.0);
    // Airfoil: continuous at the stall angles and through 90 degrees.
    for a_deg in [
        a.alpha0_rad.to_degrees() + a.cl_max / a.cl_alpha_per_rad * 57.29577951308232,
        a.alpha0_rad.to_degrees() + a.cl_min / a.cl_alpha_per_rad * 57.29577951308232,
        90.0,
        -90.0,
    ] {
        let (c1, d1) = a.coefficients((a_deg - 1e-7).to_radians());
        let (c2, d2) = a.coefficients((a_deg + 1e-7).to_radians());
        assert!(
            (c1 - c2).abs() < 1e-5 && (d1 - d2).abs() < 1e-5,
            "at {a_deg}: {c1} {c2} {d1} {d2}"
        );
    }
}
