//! Tests of the gear on a flat-earth rigid body, with a **representative** gear for a
//! 1960 kg high-wing twin (the P68B's maximum take-off weight; the geometry, stiffness
//! and damping are assumed, not P68B data).

use super::*;
use crate::dynamics::{Integrator, OdeState};
use crate::math::{Euler, Quat};
use crate::units::G0_MPS2;

const MASS_KG: f64 = 1960.0;
/// CG height above the uncompressed contact points, m (assumed).
const CG_HEIGHT_M: f64 = 1.25;
/// Nose wheel ahead of the CG, main wheels behind it, m (assumed: 3.45 m wheelbase,
/// 16 % of the weight on the nose).
const X_NOSE_M: f64 = 2.9;
const X_MAIN_M: f64 = -0.55;
const Y_MAIN_M: f64 = 1.2;
const MU_BRAKE: f64 = 0.5;
const MU_ROLL: f64 = 0.02;
const MAX_STEER_DEG: f64 = 20.0;

fn contact(
    name: &str,
    x: f64,
    y: f64,
    k: f64,
    c: f64,
    brake: BrakeGroup,
    steer_deg: f64,
) -> Contact {
    Contact {
        name: name.into(),
        position_m: Vector3::new(x, y, CG_HEIGHT_M),
        stiffness_npm: k,
        damping_compression_nspm: c,
        damping_rebound_nspm: 1.5 * c,
        max_travel_m: 0.25,
        bump_stiffness_npm: 10.0 * k,
        rolling_friction: MU_ROLL,
        static_friction: 0.8,
        dynamic_friction: 0.5,
        brake,
        max_brake_coefficient: if brake == BrakeGroup::None {
            0.0
        } else {
            MU_BRAKE
        },
        max_steer_rad: steer_deg.to_radians(),
    }
}

/// Mains 1.2e5 N/m (6.7 cm static), nose 5e4 N/m; damping about 0.45 of critical.
pub(crate) fn tricycle() -> GearModel {
    GearModel::new(vec![
        contact(
            "nose",
            X_NOSE_M,
            0.0,
            5.0e4,
            3.5e3,
            BrakeGroup::None,
            MAX_STEER_DEG,
        ),
        contact(
            "left",
            X_MAIN_M,
            -Y_MAIN_M,
            1.2e5,
            8.0e3,
            BrakeGroup::Left,
            0.0,
        ),
        contact(
            "right",
            X_MAIN_M,
            Y_MAIN_M,
            1.2e5,
            8.0e3,
            BrakeGroup::Right,
            0.0,
        ),
    ])
    .unwrap()
}

/// Flat-earth rigid body: position NED (CG, origin on the runway), velocity body axes,
/// attitude, body rates.
#[derive(Debug, Clone, Copy)]
struct Body {
    pos_ned_m: Vector3<f64>,
    v_body_mps: Vector3<f64>,
    q: Quat,
    omega_body_radps: Vector3<f64>,
}

#[derive(Debug, Clone, Copy)]
struct BodyRate {
    d_pos: Vector3<f64>,
    d_v: Vector3<f64>,
    d_q: Quat,
    d_omega: Vector3<f64>,
}

impl OdeState for Body {
    type Derivative = BodyRate;
    fn add_scaled(&self, d: &BodyRate, k: f64) -> Self {
        Body {
            pos_ned_m: self.pos_ned_m + d.d_pos * k,
            v_body_mps: self.v_body_mps + d.d_v * k,
            q: self.q.add_scaled(&d.d_q, k),
            omega_body_radps: self.omega_body_radps + d.d_omega * k,
        }
    }
    fn accumulate(acc: &mut BodyRate, d: &BodyRate, w: f64) {
        acc.d_pos += d.d_pos * w;
        acc.d_v += d.d_v * w;
        acc.d_q = acc.d_q.add_scaled(&d.d_q, w);
        acc.d_omega += d.d_omega * w;
    }
    fn renormalize(&mut self) {
        self.q = self.q.normalized();
    }
}

struct Sim {
    gear: GearModel,
    terrain: FlatTerrain,
    inertia: Matrix3<f64>,
    brake: f64,
    steering: f64,
    /// Extra force at the CG, body axes (thrust), and upward force in NED (lift).
    thrust_body_n: Vector3<f64>,
    lift_n: f64,
}

impl Sim {
    fn new() -> Self {
        Sim {
            gear: tricycle(),
            terrain: FlatTerrain { elevation_m: 0.0 },
            // Representative inertia of a 12 m span twin, kg m².
            inertia: Matrix3::from_diagonal(&Vector3::new(5000.0, 4000.0, 8500.0)),
            brake: 0.0,
            steering: 0.0,
            thrust_body_n: Vector3::zeros(),
            lift_n: 0.0,
        }
    }

    fn gear_inputs(&self, b: &Body) -> GearInputs {
        GearInputs {
            lat_rad: 0.0,
            lon_rad: 0.0,
            cg_height_m: -b.pos_ned_m.z,
            c_ned_to_body: b.q.to_dcm(),
            v_body_mps: b.v_body_mps,
            omega_body_radps: b.omega_body_radps,
            cg_m: Vector3::zeros(),
            brake_left: self.brake,
            brake_right: self.brake,
            steering: self.steering,
        }
    }

    fn rate(&self, b: &Body) -> BodyRate {
        let c = b.q.to_dcm();
        let g = evaluate(&self.gear, &self.terrain, &self.gear_inputs(b));
        let f = g.f_body_n + self.thrust_body_n + c * Vector3::new(0.0, 0.0, -self.lift_n);
        let w = b.omega_body_radps;
        BodyRate {
            d_pos: c.transpose() * b.v_body_mps,
            d_v: f / MASS_KG + c * Vector3::new(0.0, 0.0, G0_MPS2) - w.cross(&b.v_body_mps),
            d_q: b.q.derivative(&w),
            d_omega: self.inertia.try_inverse().unwrap()
                * (g.m_body_nm - w.cross(&(self.inertia * w))),
        }
    }

    fn step(&self, b: &Body, h: f64) -> Body {
        Integrator::Rk4
            .step(b, 0.0, h, |_, _, x: &Body| self.rate(x))
            .0
    }
}

fn at_rest(height_above_ground_m: f64, theta_deg: f64) -> Body {
    Body {
        pos_ned_m: Vector3::new(0.0, 0.0, -(CG_HEIGHT_M + height_above_ground_m)),
        v_body_mps: Vector3::zeros(),
        q: Quat::from_euler(Euler::from_deg(0.0, theta_deg, 0.0)),
        omega_body_radps: Vector3::zeros(),
    }
}

fn settled(sim: &Sim, h: f64) -> Body {
    let mut b = at_rest(0.02, 0.0);
    for _ in 0..(4.0 / h) as usize {
        b = sim.step(&b, h);
    }
    b
}

#[test]
fn sits_still_on_three_contacts_with_the_lever_rule_loads() {
    let w = MASS_KG * G0_MPS2;
    for h in [0.001, 0.005] {
        let mut sim = Sim::new();
        sim.brake = 1.0;
        let mut b = settled(&sim, h);
        let p0 = b.pos_ned_m;
        let mut vmax: f64 = 0.0;
        for _ in 0..(5.0 / h) as usize {
            b = sim.step(&b, h);
            vmax = vmax.max(b.v_body_mps.norm());
        }
        let g = evaluate(&sim.gear, &sim.terrain, &sim.gear_inputs(&b));
        let nose = g.contacts[0].normal_force_n;
        let mains = g.contacts[1].normal_force_n + g.contacts[2].normal_force_n;
        // Lever rule: nose carries W x_main / wheelbase.
        let want_nose = w * (-X_MAIN_M) / (X_NOSE_M - X_MAIN_M);
        assert!(
            (nose - want_nose).abs() < 0.01 * w,
            "h {h}: nose {nose} vs {want_nose}"
        );
        assert!((nose + mains - w).abs() < 1e-3 * w);
        // Static compressions W_i / k_i, within the travel.
        assert!((g.contacts[1].compression_m - mains / 2.0 / 1.2e5).abs() < 1e-3);
        assert!(
            (b.pos_ned_m - p0).norm() < 1e-3,
            "h {h}: moved {:?}",
            b.pos_ned_m - p0
        );
        println!(
            "h {h}: nose {nose:.1} N (lever rule {want_nose:.1}), moved {:.2e} m, max speed {vmax:.2e} m/s",
            (b.pos_ned_m - p0).norm()
        );
        assert!(vmax < 1e-3, "h {h}: creep {vmax} m/s");
        assert!(g.weight_on_wheels());
    }
}

#[test]
fn creep_against_idle_thrust_with_brakes_obeys_the_documented_bound() {
    let h = 0.002;
    let mut sim = Sim::new();
    sim.brake = 1.0;
    let mut b = settled(&sim, h);
    // Idle thrust of two engines, ~150 N each (assumed).
    sim.thrust_body_n = Vector3::new(300.0, 0.0, 0.0);
    for _ in 0..(3.0 / h) as usize {
        b = sim.step(&b, h);
    }
    let x0 = b.pos_ned_m.x;
    for _ in 0..(5.0 / h) as usize {
        b = sim.step(&b, h);
    }
    let creep = (b.pos_ned_m.x - x0) / 5.0;
    let g = evaluate(&sim.gear, &sim.terrain, &sim.gear_inputs(&b));
    // Small-load form of the bound: v = eps F_t / sum(mu_i F_n,i).
    let mu_fn: f64 = sim
        .gear
        .contacts()
        .iter()
        .zip(&g.contacts)
        .map(|(c, o)| {
            let mu = c.rolling_friction
                + if c.brake == BrakeGroup::None {
                    0.0
                } else {
                    c.max_brake_coefficient
                };
            mu * o.normal_force_n
        })
        .sum();
    let bound = sim.gear.creep_speed_mps() * 300.0 / mu_fn;
    println!(
        "creep {:.3} mm/s, bound {:.3} mm/s",
        creep * 1e3,
        bound * 1e3
    );
    assert!(creep > 0.0 && creep < 1e-3, "creep {creep} m/s");
    assert!(
        (creep - bound).abs() < 0.05 * bound,
        "creep {creep} vs bound {bound}"
    );
}

#[test]
fn braking_stops_in_the_distance_load_transfer_predicts() {
    let h = 0.002;
    let mut sim = Sim::new();
    let mut b = settled(&sim, h);
    let v0 = 20.0;
    b.v_body_mps.x = v0;
    sim.brake = 1.0;
    let x0 = b.pos_ned_m.x;
    let mut t = 0.0;
    let mut cg_height = 0.0;
    while b.v_body_mps.x > 0.05 && t < 30.0 {
        b = sim.step(&b, h);
        t += h;
        cg_height = -b.pos_ned_m.z;
    }
    let dist = b.pos_ned_m.x - x0;
    // Constant deceleration with load transfer to the unbraked nose (Gillespie,
    // Fundamentals of Vehicle Dynamics, 1992, ch. 3):
    // a = g (mu_b d_n + mu_r d_m) / (l + (mu_b - mu_r) h).
    let mu_b = MU_ROLL + MU_BRAKE;
    let (d_n, d_m) = (X_NOSE_M, -X_MAIN_M);
    let a = G0_MPS2 * (mu_b * d_n + MU_ROLL * d_m) / (d_n + d_m + (mu_b - MU_ROLL) * cg_height);
    let want = v0 * v0 / (2.0 * a);
    println!("braking from {v0} m/s: stopped in {dist:.2} m, predicted {want:.2} m");
    assert!(
        (dist - want).abs() < 0.04 * want,
        "stopped in {dist} m, predicted {want} m"
    );
    // And well short of the no-transfer estimate mu g.
    assert!(dist > v0 * v0 / (2.0 * mu_b * G0_MPS2 * d_n / (d_n + d_m)));
    // Then, once the pitch rocking after the stop has died out, it stays put.
    for _ in 0..1500 {
        b = sim.step(&b, h);
    }
    let x1 = b.pos_ned_m.x;
    for _ in 0..1000 {
        b = sim.step(&b, h);
    }
    assert!(
        (b.pos_ned_m.x - x1).abs() < 1e-3,
        "moved {} m",
        b.pos_ned_m.x - x1
    );
}

#[test]
fn nose_wheel_steering_turns_on_the_kinematic_radius() {
    let h = 0.002;
    let mut sim = Sim::new();
    let mut b = settled(&sim, h);
    let v = 3.0;
    b.v_body_mps.x = v;
    sim.steering = 1.0;
    // Thrust to balance rolling resistance.
    sim.thrust_body_n = Vector3::new(MU_ROLL * MASS_KG * G0_MPS2, 0.0, 0.0);
    for _ in 0..(15.0 / h) as usize {
        b = sim.step(&b, h);
    }
    let speed = b.v_body_mps.norm();
    let r_yaw = b.omega_body_radps.z;
    assert!(r_yaw > 0.0, "steering right turns right");
    // Ackermann (tricycle): the turn centre is on the main-axle line at l / tan(delta)
    // from the axle's midpoint; the CG is d_m ahead of the axle.
    let l = X_NOSE_M - X_MAIN_M;
    let r_axle = l / MAX_STEER_DEG.to_radians().tan();
    let want = (r_axle * r_axle + X_MAIN_M * X_MAIN_M).sqrt();
    let got = speed / r_yaw;
    println!("turn radius {got:.3} m, kinematic {want:.3} m");
    assert!(
        (got - want).abs() < 0.05 * want,
        "radius {got} m vs {want} m"
    );
}

#[test]
fn touchdown_at_2_mps_stays_within_the_strut_travel() {
    // Landing-impact assumptions of the Part 23 landing-load rules (14 CFR 23.473,
    // before amendment 23-64): wing lift of up to two thirds of the weight during the
    // impact. Main wheels first at 5 degrees nose up; 2 m/s and the Part 23 limit
    // descent velocity 4.4 (W/S)^(1/4) ft/s = 2.9 m/s for W/S = 21.6 lb/ft².
    for sink in [2.0, 2.9] {
        let h = 0.001;
        let mut sim = Sim::new();
        sim.lift_n = 2.0 / 3.0 * MASS_KG * G0_MPS2;
        let mut b = at_rest(0.0, 5.0);
        // Put the lowest contact 1 cm above the runway, sinking, at 30 m/s.
        let low = sim
            .gear
            .contacts()
            .iter()
            .map(|c| (b.q.to_dcm().transpose() * c.position_m).z)
            .fold(f64::MIN, f64::max);
        b.pos_ned_m.z = -(low + 0.01);
        b.v_body_mps = b.q.to_dcm() * Vector3::new(30.0, 0.0, sink);
        let mut max_delta = [0.0f64; 3];
        for _ in 0..(3.0 / h) as usize {
            b = sim.step(&b, h);
            let g = evaluate(&sim.gear, &sim.terrain, &sim.gear_inputs(&b));
            for (m, c) in max_delta.iter_mut().zip(&g.contacts) {
                *m = m.max(c.compression_m);
                assert!(!c.bottomed, "sink {sink}: bottomed");
            }
        }
        println!("sink {sink} m/s: max compression {max_delta:.3?} m");
        for (i, c) in sim.gear.contacts().iter().enumerate() {
            assert!(
                max_delta[i] < c.max_travel_m,
                "sink {sink}: {} compressed {}",
                c.name,
                max_delta[i]
            );
        }
        assert!(
            max_delta[1] > 0.05,
            "sink {sink}: the mains took the impact"
        );
        // Settled on the wheels, not bouncing away.
        assert!(b.v_body_mps.z.abs() < 0.05 && -b.pos_ned_m.z < CG_HEIGHT_M);
    }
}

#[test]
fn no_nan_at_zero_speed_or_at_the_surface_or_vertical() {
    let gear = tricycle();
    let t = FlatTerrain { elevation_m: 0.0 };
    let base = GearInputs {
        lat_rad: 0.7,
        lon_rad: 0.2,
        cg_height_m: CG_HEIGHT_M - 0.05,
        c_ned_to_body: Matrix3::identity(),
        v_body_mps: Vector3::zeros(),
        omega_body_radps: Vector3::zeros(),
        cg_m: Vector3::zeros(),
        brake_left: 1.0,
        brake_right: 0.0,
        steering: -1.0,
    };
    let vertical = Quat::from_euler(Euler::from_deg(0.0, 90.0, 0.0)).to_dcm();
    for inp in [
        base,
        GearInputs {
            cg_height_m: CG_HEIGHT_M,
            ..base
        },
        GearInputs {
            c_ned_to_body: vertical,
            cg_height_m: 0.5,
            ..base
        },
        GearInputs {
            lat_rad: std::f64::consts::FRAC_PI_2,
            ..base
        },
    ] {
        let g = evaluate(&gear, &t, &inp);
        assert!(
            g.f_body_n
                .iter()
                .chain(g.m_body_nm.iter())
                .all(|x| x.is_finite()),
            "{g:?}"
        );
        // Pure: the same inputs give the same outputs.
        assert_eq!(g, evaluate(&gear, &t, &inp));
    }
    // At rest: exactly no friction, just the springs.
    let g = evaluate(&gear, &t, &base);
    assert!(g.f_body_n.x == 0.0 && g.f_body_n.y == 0.0 && g.f_body_n.z < 0.0);
    // Airborne: nothing at all.
    let g = evaluate(
        &gear,
        &t,
        &GearInputs {
            cg_height_m: 10.0,
            ..base
        },
    );
    assert_eq!(g.f_body_n, Vector3::zeros());
    assert!(!g.weight_on_wheels());
}

#[test]
fn a_sloped_terrain_is_felt_along_its_normal() {
    struct Slope;
    impl Terrain for Slope {
        fn elevation_m(&self, _: f64, _: f64) -> f64 {
            0.0
        }
        fn normal_ned(&self, _: f64, _: f64) -> Vector3<f64> {
            // 3 degrees, rising to the north.
            let a = 3f64.to_radians();
            Vector3::new(-a.sin(), 0.0, -a.cos())
        }
    }
    let gear = tricycle();
    let inp = GearInputs {
        lat_rad: 0.0,
        lon_rad: 0.0,
        cg_height_m: CG_HEIGHT_M - 0.05,
        c_ned_to_body: Matrix3::identity(),
        v_body_mps: Vector3::zeros(),
        omega_body_radps: Vector3::zeros(),
        cg_m: Vector3::zeros(),
        brake_left: 0.0,
        brake_right: 0.0,
        steering: 0.0,
    };
    let g = evaluate(&gear, &Slope, &inp);
    // The normal force leans back (south) with the slope.
    assert!(g.f_body_n.x < 0.0);
    assert!((g.f_body_n.x / g.f_body_n.z - 3f64.to_radians().tan()).abs() < 1e-9);
}
